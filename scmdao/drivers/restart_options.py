"""
The options a case file sets for the staged drivers, defined once for the driver and the schema.

`scmdao.drivers.random_restart.RandomRestartDriver` declares its options from `CASE_OPTIONS`,
`scmdao.drivers.global_search.GlobalSearchDriver` from `GLOBAL_OPTIONS`; `scmdao.problem.case`
checks a case's ``[driver]`` table with `case_options`, against the same tables. This module
imports no OpenMDAO, so that a case file is checked before the model loads.
"""

import math

from scmdao.core.errors import InputError, InputTypeError, integer, is_number

#: The options a case file's ``[driver]`` table may set: name -> (kind, default, what is allowed).
#: The driver declares them from this table and `case_options` checks a case against it.
CASE_OPTIONS = {
    'radius': (
        'positive',
        0.1,
        'a number > 0 (normalized design space, each variable scaled to [0, 1])',
    ),
    'max_samples': ('count', 50, 'an integer >= 1'),
    'seed': ('integer', 0, 'an integer'),
    'radius_from_switches': ('bool', False, 'true or false'),
    'search_batch': ('count', 1, 'an integer >= 1 (samples per batch of the random search)'),
}

#: The ``desc`` of each option.
DESCRIPTIONS = {
    'radius': 'radius of the search and restriction ball in the normalized design space (each '
    'design variable scaled to [0, 1])',
    'max_samples': 'largest number of random samples in the search stage',
    'seed': 'seed of the random search',
    'radius_from_switches': 'derive the radius from how often the operational constraints '
    'switch between feasible and infeasible along the first path',
    'search_batch': 'samples evaluated per batch of the search; the search stops at the end of '
    'the first batch with a feasible sample (the same value gives the same run serially and on '
    'any number of MPI ranks; under MPI at least the number of model copies is used)',
}


#: The samplers of the GlobalSearch driver (``scipy.stats.qmc``, scrambled and seeded).
SAMPLERS = ('sobol', 'lhs')

#: The GlobalSearch options a case file may set, as `CASE_OPTIONS`.
GLOBAL_OPTIONS = {
    'n_samples': ('count', 64, 'an integer >= 1 (samples of the design box)'),
    'sampler': ('choice', 'sobol', f'one of {list(SAMPLERS)}'),
    'seed': ('integer', 0, 'an integer'),
    'n_screen': (
        'count',
        8,
        'an integer >= 1 (best cheap-feasible samples evaluated with every constraint)',
    ),
    'n_starts': ('count', 3, 'an integer >= 1 (local optimizations from distinct candidates)'),
    'cluster_distance': (
        'nonnegative',
        0.1,
        'a number >= 0 (normalized max-norm distance, each variable scaled to [0, 1])',
    ),
    'cheap_first': ('bool', True, 'true or false'),
    'polish': ('bool', True, 'true or false'),
    'include_initial': ('bool', True, 'true or false'),
}

#: The ``desc`` of each GlobalSearch option.
GLOBAL_DESCRIPTIONS = {
    'n_samples': 'number of samples of the normalized design box in the sample stage',
    'sampler': "quasi-random sampler of the sample stage: 'sobol' or 'lhs' (Latin hypercube), "
    'scrambled and seeded',
    'seed': 'seed of the sampler',
    'n_screen': 'number of cheap-feasible samples, best objective first, evaluated with every '
    'constraint (the expensive ones too) in the screen stage',
    'n_starts': 'number of local optimizations, each from the best of a distinct basin',
    'cluster_distance': 'normalized max-norm distance under which two candidates count as the '
    'same basin',
    'cheap_first': 'each local run first optimizes without the expensive constraints, checks '
    'that optimum with every constraint, and optimizes with every constraint from it only if it '
    'violates one (the reference strategy from each start)',
    'polish': 'improve each local optimization that ended well from its end: optimize without '
    'the expensive and relaxed constraints and check that optimum with every constraint after '
    'the sample hook has re-set the state there (scmdao: the standalone trims of that design, '
    "which may be on a better branch than the run's own); if it is infeasible, run once more "
    'from the end with every constraint',
    'include_initial': 'make the first local run from the design the driver starts from, before '
    'the runs from the candidates: its first part leaves the relaxed constraints out as well (the '
    "reference strategy's first two stages from there)",
}


def check_positive(name, value):
    """An OpenMDAO ``check_valid``: the option's value must be > 0."""
    if not value > 0.0:
        raise ValueError(f"Value ({value}) of option '{name}' must be > 0.")


def case_options(
    table, where='driver', error=InputError, type_error=InputTypeError, options=CASE_OPTIONS
):
    """
    A staged driver's options of a case's driver table, checked and completed with defaults.

    Parameters
    ----------
    table : Mapping
        The case's ``[driver]`` table (other keys are ignored).
    where : str
        The table's name, for messages (``driver.radius = ...``).
    error, type_error : type
        The exceptions of a bad value and of a value of the wrong type.
    options : dict
        The driver's table: `CASE_OPTIONS` (RandomRestart) or `GLOBAL_OPTIONS` (GlobalSearch).

    Returns
    -------
    dict
        Every key of ``options``, as the driver's option takes it.
    """
    out = {}
    for key, (kind, default, allowed) in options.items():
        v = table.get(key, default)
        msg = f'{where}.{key} = {v!r} must be {allowed}'
        if kind == 'bool':
            if not isinstance(v, bool):
                raise type_error(msg)
        elif kind == 'choice':
            if not isinstance(v, str):
                raise type_error(msg)
            if v not in SAMPLERS:
                raise error(msg)
        elif kind in ('positive', 'nonnegative'):
            if not is_number(v):
                raise type_error(msg)
            if not (math.isfinite(v) and (v > 0.0 if kind == 'positive' else v >= 0.0)):
                raise error(msg)
            v = float(v)
        else:
            try:
                v = integer(f'{where}.{key}', v)
            except TypeError:
                raise type_error(msg) from None
            if kind == 'count' and v < 1:
                raise error(msg)
        out[key] = v
    return out
