"""
The minimum-time maneuver of a design: ``scmdao.api.maneuver``.

The NLP is built once per (intervals, environment, options, limits) and cached; each call sets
the design as NLP parameters. A cold solve tries a few starting guesses (a steady turn trim at
several load factors between level-trim ends) and keeps the fastest converged one; a warm solve
starts from a previous result's primal-dual point.
"""

from functools import lru_cache

import numpy as np

from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.core.errors import integer, number
from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
from scmdao.geometry.design import Design, make_design
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.transcription import ManeuverError, ManeuverNLP
from scmdao.trim.solve import TrimError, trim

#: Load factors of the steady-turn trims used as cold-start guesses.
START_LOAD_FACTORS = (1.2, 1.5, 2.0)
#: Default number of grid intervals (docs/model.md, "Grid convergence").
DEFAULT_INTERVALS = 40


@lru_cache(maxsize=8)
def maneuver_nlp(
    intervals=DEFAULT_INTERVALS,
    env=DEFAULT_ENVIRONMENT,
    opts=DEFAULT_OPTIONS,
    limits=DEFAULT_MANEUVER_LIMITS,
    max_iter=500,
    max_wall_time=120.0,
):
    """
    The cached `ManeuverNLP` for a problem structure.

    Parameters
    ----------
    intervals : int
        Number of grid intervals.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ManeuverLimits
        Control and path limits.
    max_iter : int
        IPOPT iteration limit.
    max_wall_time : float
        IPOPT time limit (s).

    Returns
    -------
    ManeuverNLP
        The NLP.
    """
    return ManeuverNLP(
        intervals, env=env, opts=opts, limits=limits, max_iter=max_iter, max_wall_time=max_wall_time
    )


def _design(design, speed):
    d = design if isinstance(design, Design) else make_design(design)
    if speed is not None:
        d = make_design(d.as_dict(), speed=float(speed))
    return d


def _level_trim(d, env, opts, limits, warm_start):
    """The level trim that starts the maneuver: from the default guess, else from a warm start."""
    guesses = [None]
    if warm_start is not None:
        y0 = [
            warm_start.states[k][0] for k in ('roll', 'pitch', 'yaw', 'u', 'v', 'w', 'p', 'q', 'r')
        ]
        guesses.append(np.array(y0 + list(warm_start.start_controls.values())))
    err = None
    for guess in guesses:
        try:
            return trim(d, env=env, opts=opts, limits=limits.controls, guess=guess).vector
        except TrimError as e:
            err = e
    raise ManeuverError(
        f'the design cannot trim in level flight, so it cannot start the maneuver: {err}'
    )


def _bound_hit(result):
    """Which bound of IPOPT a failed result hit, for its message ('' if none)."""
    if result.status == 'Maximum_Iterations_Exceeded':
        return " (IPOPT's iteration limit, maneuver_nlp(max_iter=...), was hit)"
    if result.status == 'Maximum_WallTime_Exceeded':
        return " (IPOPT's wall-time limit, maneuver_nlp(max_wall_time=...), was hit)"
    return ''


def maneuver(
    design=None,
    speed=None,
    heading_change_deg=40.0,
    intervals=DEFAULT_INTERVALS,
    env=DEFAULT_ENVIRONMENT,
    opts=DEFAULT_OPTIONS,
    limits=DEFAULT_MANEUVER_LIMITS,
    fixed_time=None,
    warm_start=None,
    start_load_factors=START_LOAD_FACTORS,
    raise_on_failure=True,
):
    """
    Solve the minimum-time heading change of a design (SPEC section 7).

    Parameters
    ----------
    design : Design, Mapping or None
        The vehicle (nominal if None).
    speed : float or None
        Design speed V (m/s) at start and end; default the design's.
    heading_change_deg : float
        Heading change (deg), positive to port.
    intervals : int
        Grid intervals N.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ManeuverLimits
        Control and path limits.
    fixed_time : float or None
        Solve for this final time instead of minimizing it (a feasibility problem).
    warm_start : ManeuverResult or None
        A previous solution (of the same intervals and limits) to start from.
    start_load_factors : sequence of float
        Load factors of the cold-start guesses.
    raise_on_failure : bool
        Raise `ManeuverError` if no solve converges (default); else return the last result.

    Returns
    -------
    ManeuverResult
        Time, histories, margins and the sensitivities dT*/dp.
    """
    d = _design(design, speed)
    heading_change_deg = number('heading_change_deg', heading_change_deg, positive=True)
    intervals = integer('intervals', intervals, minimum=4)
    if fixed_time is not None:
        fixed_time = number('fixed_time', fixed_time, positive=True)
    chi = np.deg2rad(heading_change_deg)
    nlp = maneuver_nlp(intervals, env, opts, limits)
    p = nlp.parameters(d.as_dict(), chi)
    results = []
    if warm_start is not None:
        results.append(
            nlp.solve(
                p, nlp.predict(warm_start, p), warm=warm_start.multipliers, fixed_time=fixed_time
            )
        )
    if not (results and results[-1].success):
        level = _level_trim(d, env, opts, limits, warm_start)
        for n in start_load_factors:
            try:
                turn = trim(d, load_factor=n, env=env, opts=opts, limits=limits.controls).vector
            except TrimError:
                continue
            x0 = nlp.initial_guess(level, turn, d.speed, chi, time_guess=fixed_time)
            results.append(nlp.solve(p, x0, fixed_time=fixed_time))
        if not results:
            x0 = nlp.initial_guess(level, level, d.speed, chi, time_guess=fixed_time or 5.0)
            results.append(nlp.solve(p, x0, fixed_time=fixed_time))
    good = [r for r in results if r.success]
    if good:
        best = min(good, key=lambda r: r.time)
        best.solve_time = sum(r.solve_time for r in results)
        best.iterations_total = sum(r.iterations for r in results)
        return best
    last = results[-1]
    if raise_on_failure:
        raise ManeuverError(
            f'maneuver NLP failed: IPOPT status {last.status!r} after {last.iterations} '
            f'iterations ({len(results)} start(s))'
            + _bound_hit(last)
            + f'; heading change {heading_change_deg} deg'
            + (f', fixed time {fixed_time} s' if fixed_time is not None else '')
            + f'; design {dict(d.as_dict())}'
        )
    return last
