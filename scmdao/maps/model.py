"""
The OpenMDAO problem of a design-space map: one model evaluation per grid point.

    design inputs (auto-IVC) -> geometry -> cavity -> level_trim (solved) [-> turn_trim (solved)]
                             -> performance (range) -> maneuver (T_mocp) -> maneuver_margin

The model is the study's (`scmdao.problem.model.build_model`) with the trims solved inside it
(`TrimSolve`) instead of by the driver, the maneuver by its own NLP (`Maneuver`,
cold-started at every point so that a point's value does not depend on the order of the
points). The two map variables are the samples of a `MapDriver`; the others stay at the case's
values.
"""

import numpy as np
import openmdao.api as om

from scmdao.config import registry
from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.config.variables import add_registered_output
from scmdao.core.errors import InputError
from scmdao.core.parallel import check_procs_per_model, setup_problem
from scmdao.core.recording import add_recorders, problem_options
from scmdao.core.work import check
from scmdao.geometry.design import DESIGN_INPUTS, DESIGN_VARIABLES
from scmdao.maneuver.solve import DEFAULT_INTERVALS
from scmdao.maps.driver import MapDriver
from scmdao.maps.margin_comp import ManeuverMargin
from scmdao.problem.model import DEFAULT_HEADING_CHANGE, build_model

__all__ = ['DEFAULT_HEADING_CHANGE', 'MapError', 'build_map_problem', 'map_grid', 'map_samples']

_MAX_TIME = registry.lookup('max_time')


class MapError(InputError):
    """A map request that cannot be evaluated; the message names the value and what is allowed."""


def map_grid(case, x_name, y_name, nx, ny, x_range=None, y_range=None):
    """
    The grid vectors of a map over two design variables of a case.

    Parameters
    ----------
    case : Case
        The case: its bounds give the default ranges.
    x_name, y_name : str
        The map variables (design variables).
    nx, ny : int
        Number of grid values of each (>= 2).
    x_range, y_range : tuple or None
        (lower, upper); default the case's bounds of that variable.

    Returns
    -------
    tuple of ndarray
        ``(x_values, y_values)``.
    """
    for n in (x_name, y_name):
        if n not in DESIGN_VARIABLES:
            raise MapError(
                f'map variable {n!r} is not a design variable; allowed: {sorted(DESIGN_VARIABLES)}'
            )
    if x_name == y_name:
        raise MapError(f'the two map variables must differ (both are {x_name!r})')
    for label, n in (('x', nx), ('y', ny)):
        if not isinstance(n, (int, np.integer)) or n < 2:
            raise MapError(f'grid size {label} = {n!r} must be an integer >= 2')
    vectors = []
    for name, size, rng in ((x_name, nx, x_range), (y_name, ny, y_range)):
        if rng is None:
            if name not in case.bounds:
                raise MapError(
                    f'map variable {name!r} has no bounds in case {case.name!r} (its design '
                    f'variables: {sorted(case.bounds)}); give its range explicitly'
                )
            rng = case.bounds[name]
        lo, hi = (float(v) for v in rng)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise MapError(f'range of {name!r} = ({lo}, {hi}) must be finite with lower < upper')
        vectors.append(np.linspace(lo, hi, size))
    return tuple(vectors)


def map_samples(x_name, x_values, y_name, y_values):
    """
    The samples of a map, row by row: sample ``k = i * nx + j`` is ``(x_values[j], y_values[i])``.

    Parameters
    ----------
    x_name, y_name : str
        The map variables.
    x_values, y_values : array_like
        Grid vectors.

    Returns
    -------
    list of dict
        Samples in the form `om.AnalysisDriver` takes.
    """
    x_units, y_units = DESIGN_INPUTS[x_name][0], DESIGN_INPUTS[y_name][0]
    return [
        {x_name: {'val': float(x), 'units': x_units}, y_name: {'val': float(y), 'units': y_units}}
        for y in y_values
        for x in x_values
    ]


def map_max_times(case, max_times=None):
    """The T_max limits of a map: ``max_times`` as floats, else the case's T_max, else 5 s."""
    if max_times is None:
        man = case.maneuver or {}
        max_times = [man['max_time']] if 'max_time' in man else [5.0]
    return [float(t) for t in max_times]


def build_map_problem(
    case,
    x_name,
    x_values,
    y_name,
    y_values,
    max_times=None,
    recorder=None,
    run_parallel=False,
    procs_per_model=1,
    progress=None,
    model_options=DEFAULT_OPTIONS,
    name=None,
    comm=None,
    sample_numbers=None,
    reports=False,
):
    """
    Build the problem and driver of a design-space map of a case.

    Parameters
    ----------
    case : Case
        The case: the values of the variables not mapped, the turn load factor and the maneuver.
    x_name, y_name : str
        The map variables.
    x_values, y_values : array_like
        Grid vectors.
    max_times : sequence of float or None
        Maneuver-time limits T_max of the feasible regions (default: the case's T_max, else 5 s).
    recorder : om.CaseRecorder or None
        Recorder of every point (all inputs and outputs).
    run_parallel : bool
        Spread the points over the MPI ranks.
    procs_per_model : int
        Ranks per model copy.
    progress : callable or None
        Progress callback of `MapDriver`.
    model_options : ModelOptions
        Modelling options.
    name : str or None
        Problem name (default ``<case>_map``).
    comm : MPI.Comm or None
        Communicator (default: the world's under MPI).
    sample_numbers : sequence of int or None
        Evaluate only these grid points (sample ``k = i * nx + j``; a resumed map evaluates the
        points its recorder misses); default all.
    reports : bool or path
        OpenMDAO's reports: off (default), on, or on under this directory (see
        `scmdao.core.recording.problem_options`).

    Returns
    -------
    om.Problem
        The set-up problem.
    """
    man = case.maneuver or {}
    max_times = map_max_times(case, max_times)
    if not max_times or any(not np.isfinite(t) or t <= 0 for t in max_times):
        raise MapError(f'max_times = {max_times} must be a non-empty list of times > 0 s')

    check_procs_per_model(procs_per_model)
    n_points = np.size(x_values) * np.size(y_values)
    check('map_points', n_points, 'grid points (x_values by y_values)', hard_only=True)
    prob = om.Problem(name=name or f'{case.name}_map', comm=comm, **problem_options(reports))
    model = prob.model
    # the grid's size, recorded with every point: a reader can tell an incomplete map
    grid = model.add_subsystem('grid', om.IndepVarComp(), promotes=['*'])
    add_registered_output(
        grid, 'grid_shape', val=[float(np.size(x_values)), float(np.size(y_values))]
    )
    maneuver = {'heading_change_deg': man.get('heading_change_deg', DEFAULT_HEADING_CHANGE)}
    maneuver['intervals'] = man.get('intervals', DEFAULT_INTERVALS)
    build_model(
        model,
        case,
        model_options=model_options,
        trims='solve',
        maneuver=maneuver,
        warm_start=False,
    )
    model.add_subsystem(
        'maneuver_margin',
        ManeuverMargin(n_limits=len(max_times)),
        promotes_inputs=['maneuver_time', 'max_time'],
        promotes_outputs=['maneuver_margin'],
    )
    for n, (units, _) in DESIGN_INPUTS.items():
        model.set_input_defaults(n, val=case.design[n], units=units)
    model.set_input_defaults('max_time', val=np.array(max_times), units=_MAX_TIME.units)

    samples = map_samples(x_name, x_values, y_name, y_values)
    if sample_numbers is not None:
        sample_numbers = [int(k) for k in sample_numbers]
        samples = [samples[k] for k in sample_numbers]
    driver = prob.driver = MapDriver(
        samples=samples,
        sample_numbers=sample_numbers,
        progress=progress,
        run_parallel=run_parallel,
        procs_per_model=procs_per_model,
    )
    if recorder is not None:
        add_recorders(driver, recorder)
    setup_problem(prob)
    return prob
