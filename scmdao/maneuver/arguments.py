"""
The door of `scmdao.maneuver.solve.maneuver` and ``maneuver_nlp``: every argument checked.

Kept apart from the solver so that the checks and the solve change independently. Each check
raises `InputError` (`InputTypeError` for a wrong type) naming the argument and what is allowed;
the sizes (intervals, starts, start guesses) are held to their hard limits
(`scmdao.core.work.LIMITS`).
"""

from scmdao.config.environment import Environment
from scmdao.config.model_options import ModelOptions
from scmdao.core.arguments import boolean, instance, optional_number, vector
from scmdao.core.errors import InputError, InputTypeError, integer, number, shown
from scmdao.core.work import check
from scmdao.geometry.design import design_or_none
from scmdao.maneuver.limits import ManeuverLimits

#: The unknowns of a level trim (`scmdao.trim.residuals.TRIM_UNKNOWNS`).
N_TRIM_UNKNOWNS = 15


def nlp_arguments(intervals, env, opts, limits, max_iter, max_wall_time):
    """
    The arguments of ``maneuver_nlp``, checked.

    Returns
    -------
    tuple
        ``(intervals, env, opts, limits, max_iter, max_wall_time)`` as the NLP takes them.
    """
    intervals = integer('intervals', intervals, minimum=4)
    check('intervals', intervals, 'intervals', hard_only=True)
    instance('env', env, Environment)
    instance('opts', opts, ModelOptions)
    instance('limits', limits, ManeuverLimits)
    max_iter = integer('max_iter', max_iter, minimum=1)
    max_wall_time = optional_number('max_wall_time', max_wall_time, positive=True)
    return intervals, env, opts, limits, max_iter, max_wall_time


def maneuver_arguments(
    design,
    speed,
    heading_change_deg,
    intervals,
    env,
    opts,
    limits,
    fixed_time,
    warm_start,
    start_load_factors,
    starts,
    raise_on_failure,
    max_wall_time,
    level_guess,
):
    """
    Check the arguments of ``maneuver`` (its types, values and work limits) before any work.

    Raises
    ------
    InputError
        On the first argument that ``maneuver`` cannot use, naming it and what is allowed.
    """
    from scmdao.maneuver.result import ManeuverResult

    design_or_none('design', design)
    optional_number('speed', speed, positive=True)
    number('heading_change_deg', heading_change_deg, positive=True)
    intervals = nlp_arguments(intervals, env, opts, limits, 1, None)[0]
    optional_number('fixed_time', fixed_time, positive=True)
    instance('warm_start', warm_start, ManeuverResult, optional=True)
    if warm_start is not None and len(getattr(warm_start, 't', ())) != intervals + 1:
        raise InputError(
            f'warm_start is a result on {len(getattr(warm_start, "t", ())) - 1} intervals; '
            f'allowed: a result of the same intervals ({intervals})'
        )
    if isinstance(start_load_factors, (str, bytes)) or not hasattr(start_load_factors, '__len__'):
        raise InputTypeError(
            f'start_load_factors = {shown(start_load_factors)} must be a sequence of load '
            'factors >= 1'
        )
    check('start_load_factors', len(start_load_factors), 'start_load_factors (its length)')
    for k, n in enumerate(start_load_factors):
        number(f'start_load_factors[{k}]', n, minimum=1.0)
    check('starts', integer('starts', starts, minimum=1), 'starts')
    boolean('raise_on_failure', raise_on_failure)
    optional_number('max_wall_time', max_wall_time, positive=True)
    vector('level_guess', level_guess, N_TRIM_UNKNOWNS, optional=True)
