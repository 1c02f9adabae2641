"""
The functions of `scmdao.api` that check their arguments here, at the public door.

The physics core takes floats, numpy arrays and CasADi symbols alike and is called inside the
models with symbols, so its functions check nothing themselves; the public namespace exports them
behind `scmdao.core.arguments.checked`, which checks each argument's type and value and raises
`InputError` naming it. The same holds for the helpers of results, maps and problems below.
"""

import os
from functools import partial

import casadi as ca

from scmdao.cavity import cavity as _cavity
from scmdao.config.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.config.limits import ControlLimits
from scmdao.config.model_options import DEFAULT_OPTIONS, ModelOptions
from scmdao.core.arguments import (
    boolean,
    checked,
    consistent,
    instance,
    quantity,
    signal_vector,
    vector,
)
from scmdao.core.errors import InputError, InputTypeError, integer, shown, writable_file
from scmdao.dynamics import eom as _eom
from scmdao.dynamics import loads as _loads
from scmdao.dynamics import vehicle as _vehicle
from scmdao.geometry import design as _design
from scmdao.geometry import mass as _mass
from scmdao.geometry.design import design_or_none
from scmdao.performance import breguet as _breguet

POSITIVE = partial(quantity, positive=True)


def _env(key, value):
    return instance(key, value, Environment)


def _opts(key, value):
    return instance(key, value, ModelOptions)


def _vehicle_arg(key, value):
    return instance(key, value, _vehicle.Vehicle)


def _sym(key, value):
    if value not in (ca.SX, ca.MX):
        raise InputTypeError(f'{key} = {shown(value)} must be casadi.SX or casadi.MX')
    return value


def _states(key, value):
    return signal_vector(key, value, 12)


def _controls(key, value):
    return signal_vector(key, value, 6)


def _result(key, value):
    from scmdao.maneuver.result import ManeuverResult

    return instance(key, value, ManeuverResult)


def _case(key, value):
    from scmdao.problem.case import Case

    return instance(key, value, Case)


def _name(key, value):
    if not isinstance(value, str):
        raise InputTypeError(f'{key} = {shown(value)} must be a design variable name (a string)')
    if value not in _design.DESIGN_VARIABLES:
        raise InputError(
            f'{key} = {shown(value)} is not a design variable; allowed: '
            f'{sorted(_design.DESIGN_VARIABLES)}'
        )
    return value


def _two_names(arguments):
    if arguments['x_name'] == arguments['y_name']:
        raise InputError(f'x_name and y_name must differ (both are {arguments["x_name"]!r})')


def _text(key, value):
    if value is not None and not isinstance(value, str):
        raise InputTypeError(f'{key} = {shown(value)} must be a string or None')
    return value


def _path(key, value, optional=False):
    if value is None and optional:
        return None
    if not isinstance(value, (str, os.PathLike)) or not isinstance(os.fspath(value), str):
        raise InputTypeError(f'{key} = {shown(value)} must be a path (a string or a Path)')
    if '\x00' in os.fspath(value) or not os.fspath(value):
        raise InputError(f'{key} = {shown(os.fspath(value))} is not a path')
    return value


def _out_dir(key, value):
    return _path(key, value, optional=True)


def _file_out(key, value):
    return None if value is None else writable_file(key, _path(key, value))


def _map_recorder(key, value):
    from scmdao.core.recording import check_recorder

    check_recorder(_path(key, value), key, kind=('map',))
    return value


def _count(key, value):
    from scmdao.core.work import check

    return check('map_points', integer(key, value, minimum=2), key, hard_only=True)


def _range(key, value):
    if value is None:
        return None
    pair = vector(key, value, 2)
    if not pair[0] < pair[1]:
        raise InputError(f'{key} = {shown(value)} must be (lower, upper) with lower < upper')
    return tuple(pair)


def _grid_vector(key, value):
    out = vector(key, value)
    if out.size < 2:
        raise InputError(f'{key} has {out.size} values; allowed: 2 or more')
    return out


def _limits(key, value):
    return instance(key, value, ControlLimits)


def _progress(key, value):
    """A progress display (`scmdao.core.progress.Display`), or None."""
    from scmdao.core.progress import Display

    return instance(key, value, Display, optional=True)


def _reports(key, value):
    if isinstance(value, (bool, type(None))):
        return bool(value)
    return _path(key, value)


cavitation_number = checked(_cavity.cavitation_number, speed=POSITIVE, env=_env)
drag_coefficient = checked(_cavity.drag_coefficient, sigma=quantity)
_DS = consistent('cavitator_diameter', 'sigma')
max_radius = checked(_cavity.max_radius, _DS, cavitator_diameter=POSITIVE, sigma=POSITIVE)
half_length = checked(_cavity.half_length, _DS, cavitator_diameter=POSITIVE, sigma=POSITIVE)
section_radius = checked(
    _cavity.section_radius,
    consistent('cavitator_diameter', 'sigma', 'x'),
    cavitator_diameter=POSITIVE,
    sigma=POSITIVE,
    x=quantity,
    smooth=boolean,
)
section_radius_rate = checked(
    _cavity.section_radius_rate,
    consistent('cavitator_diameter', 'sigma', 'x', 'speed'),
    cavitator_diameter=POSITIVE,
    sigma=POSITIVE,
    x=quantity,
    speed=POSITIVE,
    smooth=boolean,
)
loads = checked(_loads.loads, vehicle=_vehicle_arg, state=_states, control=_controls)
explicit = checked(_eom.explicit, vehicle=_vehicle_arg, state=_states, control=_controls)
implicit = checked(
    _eom.implicit,
    vehicle=_vehicle_arg,
    state_rate=_states,
    state=_states,
    control=_controls,
)
casadi_functions = checked(_eom.casadi_functions, vehicle=_vehicle_arg, sym=_sym)
vehicle_from_design = checked(
    _vehicle.vehicle_from_design, design=design_or_none, env=_env, opts=_opts
)
design_vector = checked(_design.design_vector, design=design_or_none)
mass_properties = checked(_mass.mass_properties, design=design_or_none)
breguet_range = checked(
    _breguet.breguet_range,
    consistent('speed', 'mass', 'thrust', 'a0'),
    speed=POSITIVE,
    mass=POSITIVE,
    thrust=POSITIVE,
    a0=POSITIVE,
)


def _state_derivative(design, state, control, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS):
    """
    State derivative y' = F(y, u) of a design (numpy floats).

    Parameters
    ----------
    design : Design, Mapping or None
        The vehicle (nominal if None); validated.
    state : array_like
        The 12 states in `STATE_NAMES` order (SI units, angles in rad).
    control : array_like
        The 6 controls in `CONTROL_NAMES` order.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.

    Returns
    -------
    ndarray
        Shape (12,).
    """
    return _eom.state_derivative(_vehicle.vehicle_from_design(design, env, opts), state, control)


state_derivative = checked(
    _state_derivative,
    design=design_or_none,
    state=lambda k, v: vector(k, v, 12),
    control=lambda k, v: vector(k, v, 6),
    env=_env,
    opts=_opts,
)


def _lazy(module, function, **checks):
    """A checked function of a module imported at the first call (OpenMDAO, matplotlib)."""
    import importlib

    door = []

    def call(*args, **kwargs):
        if not door:
            door.append(checked(getattr(importlib.import_module(module), function), **checks))
        return door[0](*args, **kwargs)

    call.__name__ = call.__qualname__ = function
    call.__doc__ = f'`{module}.{function}`, its arguments checked at the door (InputError).'
    return call


result_to_dict = _lazy('scmdao.maneuver.io', 'result_to_dict', result=_result)
save_result = _lazy('scmdao.maneuver.io', 'save_result', result=_result, path=_file_out)
plot_maneuver = _lazy(
    'scmdao.maneuver.io', 'plot_maneuver', result=_result, path=_file_out, title=_text
)
read_map = _lazy('scmdao.maps.reader', 'read_map', path=_map_recorder)
write_map_plots = _lazy(
    'scmdao.maps.plots', 'write_map_plots', cases_sql=_map_recorder, out_dir=_out_dir
)
map_grid = _lazy(
    'scmdao.maps.model',
    'map_grid',
    case=_case,
    x_name=_name,
    y_name=_name,
    nx=_count,
    ny=_count,
    x_range=_range,
    y_range=_range,
)
build_map_problem = _lazy(
    'scmdao.maps.model',
    'build_map_problem',
    together=_two_names,
    case=_case,
    x_name=_name,
    x_values=_grid_vector,
    y_name=_name,
    y_values=_grid_vector,
    run_parallel=boolean,
    model_options=_opts,
    name=_text,
    reports=_reports,
)
build_problem = _lazy(
    'scmdao.problem.builder',
    'build_problem',
    case=_case,
    model_options=_opts,
    limits=_limits,
    driver=boolean,
    name=_text,
    reports=_reports,
)


def _problem(key, value):
    from scmdao.problem.xdsm import check_problem

    return check_problem(key, value)


def _safe_name(key, value):
    from scmdao.core.paths import check_name

    return check_name(key, value)


xdsm_data = _lazy('scmdao.problem.xdsm', 'xdsm_data', prob=_problem)
write_xdsm = _lazy(
    'scmdao.problem.xdsm', 'write_xdsm', prob=_problem, out_dir=_path, name=_safe_name
)


def _design_values(key, value):
    """A design as the mapping `performance` reads: validated, never None."""
    if isinstance(value, _design.Design):
        return value.as_dict()
    if value is None:
        raise InputTypeError(f'{key} = None must be a Design or a mapping of design values')
    return _design.make_design(design_or_none(key, value)).as_dict()


performance = _lazy(
    'scmdao.problem.summary', 'performance', design=_design_values, env=_env, opts=_opts
)


def _kind(key, value):
    if value not in ('study', 'sweep'):
        raise InputError(f"{key} = {shown(value)} is not a kind of run; allowed: 'study', 'sweep'")
    return value


def _times(key, value):
    if value is None:
        return None
    times = vector(key, value)
    if times.size == 0 or not (times > 0.0).all():
        raise InputError(f'{key} = {shown(value)} must be a non-empty list of times > 0 s')
    return list(times)


def _grid(key, value):
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        raise InputTypeError(f'{key} = {shown(value)} must be a pair (nx, ny) of integers >= 2')
    return tuple(integer(f'{key}[{k}]', n, minimum=2) for k, n in enumerate(value))


run_study = _lazy(
    'scmdao.problem.runner',
    'run_study',
    case=_case,
    out_dir=_path,
    quiet=boolean,
    n2_dir=_out_dir,
    opts=_opts,
    resume=boolean,
    kind=_kind,
    reports=_reports,
    allow_large=boolean,
    progress=_progress,
)
run_map = _lazy(
    'scmdao.maps.run',
    'run_map',
    case=_case,
    grid=_grid,
    x_name=_name,
    y_name=_name,
    max_times=_times,
    out_dir=_out_dir,
    quiet=boolean,
    x_range=_range,
    y_range=_range,
    resume=boolean,
    reports=_reports,
    allow_large=boolean,
    progress=_progress,
)
