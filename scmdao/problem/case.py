"""
Case files: a study described in TOML, validated before any analysis.

A case names the free design variables with their bounds, the values of everything else, the
constraints switched on, and the driver. Every error names the key at fault and what is allowed.
See ``cases/*.toml`` for examples and docs/cases.md for the full schema.
"""

import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from scmdao.config import registry
from scmdao.config.environment import Environment
from scmdao.core.errors import InputError, integer, number, shown
from scmdao.core.identity import case_hash  # noqa: F401 (re-exported with the schema)
from scmdao.core.paths import MAX_DERIVED_NAME_LENGTH, check_name
from scmdao.drivers.restart_options import CASE_OPTIONS, GLOBAL_OPTIONS, case_options
from scmdao.geometry.design import DESIGN_VARIABLES, FIXED_PARAMETERS, make_design

DRIVERS = ('SLSQP', 'RandomRestart', 'GlobalSearch')
#: The options of each driver beyond ``maxiter``, ``tol`` and ``objective_ref``.
DRIVER_OPTIONS = {'SLSQP': {}, 'RandomRestart': CASE_OPTIONS, 'GlobalSearch': GLOBAL_OPTIONS}
_TOP_KEYS = {
    'name',
    'description',
    'environment',
    'design',
    'design_variables',
    'constraints',
    'driver',
    'sweep',
}
#: The design constraints bounded by a case file (registry entries); the mass has its own field.
_RATIOS = tuple(n for n in registry.CASE_BOUNDED if n != 'mass')
_CONSTRAINT_KEYS = {'configurational', 'turn', 'maneuver', *registry.CASE_BOUNDED}
_DRIVER_KEYS = {
    'name',
    'maxiter',
    'tol',
    'objective_ref',
    *CASE_OPTIONS,
    *GLOBAL_OPTIONS,
}
#: The driver-table keys every driver takes.
COMMON_DRIVER_KEYS = frozenset({'name', 'maxiter', 'tol', 'objective_ref'})
_ENV_KEYS = set(Environment.__dataclass_fields__)


class CaseError(InputError):
    """A malformed case file; the message names the key and what is allowed."""


class CaseTypeError(CaseError, TypeError):
    """A case value of the wrong type (a string or a list where a number is needed, ...)."""


def _num(key, value, positive=False, minimum=None):
    try:
        return number(key, value, positive=positive, minimum=minimum, error=CaseError)
    except TypeError as err:
        raise CaseTypeError(str(err)) from None


def _int(key, value, minimum, more=''):
    try:
        return integer(key, value, minimum=minimum, error=CaseError)
    except TypeError:
        raise CaseTypeError(
            f'{key} = {shown(value)} must be an integer >= {minimum}{more}'
        ) from None
    except CaseError:
        raise CaseError(f'{key} = {shown(value)} must be an integer >= {minimum}{more}') from None


def _table(key, value):
    if not isinstance(value, dict):
        raise CaseError(f'[{key}] must be a table, got {type(value).__name__}')
    return value


def _unknown(where, given, allowed):
    extra = sorted(set(given) - set(allowed), key=repr)
    if extra:
        raise CaseError(f'unknown key(s) {shown(extra)} in {where}; allowed: {sorted(allowed)}')


#: The largest case file read (bytes).
MAX_CASE_BYTES = 1 << 20
#: The deepest nesting of tables and lists a case may have (a case file has 4 at most).
MAX_DEPTH = 16


def _check_depth(data):
    """Refuse a case nested deeper than `MAX_DEPTH` (walked without recursion)."""
    todo = [(data, 1)]
    while todo:
        value, depth = todo.pop()
        if depth > MAX_DEPTH:
            raise CaseError(
                f'the case nests tables or lists deeper than {MAX_DEPTH} levels; allowed: at '
                f'most {MAX_DEPTH} (a case file has 4)'
            )
        if isinstance(value, dict):
            todo += [(v, depth + 1) for v in value.values()]
        elif isinstance(value, (list, tuple)):
            todo += [(v, depth + 1) for v in value]


def _pair(key, value):
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise CaseError(f'{key} = {shown(value)} must be a [lower, upper] pair')
    lo, hi = _num(f'{key}[0]', value[0]), _num(f'{key}[1]', value[1])
    if lo > hi:
        raise CaseError(f'{key}: lower {lo} > upper {hi}; allowed: lower <= upper')
    return lo, hi


def _bounds(key, lo, hi, start=None):
    """Bounds of a free design variable: lower < upper (an equal pair is refused), start inside."""
    if lo > hi:
        raise CaseError(f'design_variables.{key}: lower {lo} > upper {hi}; allowed: lower < upper')
    if lo == hi:
        raise CaseError(
            f'design_variables.{key}: lower {lo} == upper {hi}; allowed: lower < upper (to fix '
            f'{key}, remove it from [design_variables] and set design.{key} = {lo})'
        )
    if start is not None and not lo <= start <= hi:
        raise CaseError(
            f'design.{key} = {start} is outside its bounds [{lo}, {hi}] (design_variables.{key})'
        )


def _driver_options(name, table):
    """The options of driver ``name`` in a driver table, checked; keys of another refused."""
    options = DRIVER_OPTIONS[name]
    foreign = sorted(k for k in set(table) - set(options) if k in _DRIVER_KEYS - COMMON_DRIVER_KEYS)
    if foreign:
        owners = [d for d in DRIVERS if set(foreign) <= set(DRIVER_OPTIONS[d])]
        if not owners:
            raise CaseError(
                f'driver keys {foreign} are not options of driver.name = {shown(name)}; allowed: '
                f'{sorted(COMMON_DRIVER_KEYS | set(options))}'
            )
        need = ' or '.join(repr(d) for d in owners)
        raise CaseError(f'driver keys {foreign} need driver.name = {need}, not {shown(name)}')
    if not options:
        return {}
    return case_options(table, error=CaseError, type_error=CaseTypeError, options=options)


@dataclass
class Case:
    """
    A validated study description.

    Attributes
    ----------
    name : str
        Case name (used for output and N2 file names).
    description : str
        One line on what the study is.
    design : dict
        Start (and fixed) values of all design variables and fixed parameters.
    bounds : dict
        Free design variables: name -> (lower, upper).
    environment : Environment
        Operating environment.
    configurational : bool
        Enforce S22, S23, S25 (and the fin-station bound).
    mass_bounds : tuple or None
        (lower, upper) of the vehicle mass (kg).
    ratio_bounds : dict
        'cone_length_ratio' / 'aft_length_ratio' -> (lower, upper) relative to L_veh.
    turn_load_factor : float or None
        Load factor of the turning-trim constraint, or None when off.
    sweep : list or None
        Maximum maneuver times (s) of a sweep: the study is run once for each, in order.
    maneuver : dict or None
        Maneuver constraint settings (``max_time`` s, ``heading_change_deg``), or None.
    driver : dict
        ``name``, ``maxiter``, ``tol``, ``objective_ref`` (the range, in m, that scales the
        objective), and the RandomRestart or GlobalSearch options when that driver is chosen.
    source : str or None
        Path of the file the case came from.
    """

    name: str
    description: str = ''
    design: dict = field(default_factory=dict)
    bounds: dict = field(default_factory=dict)
    environment: Environment = field(default_factory=Environment)
    configurational: bool = True
    mass_bounds: tuple = None
    ratio_bounds: dict = field(default_factory=dict)
    turn_load_factor: float = None
    maneuver: dict = None
    sweep: list = None
    driver: dict = field(
        default_factory=lambda: {
            'name': 'SLSQP',
            'maxiter': 200,
            'tol': 1e-9,
            'objective_ref': 1.0e4,
        }
    )
    source: str = None


def case_from_dict(data, name='case', source=None):
    """
    Validate a case given as a mapping (the parsed TOML).

    Parameters
    ----------
    data : dict
        The case.
    name : str
        Default name if the mapping has none.
    source : str or None
        Where the data came from, for messages.

    Returns
    -------
    Case
        The validated case.

    Raises
    ------
    CaseError
        On an unknown key, a missing or mistyped value, inconsistent bounds, or a start design
        outside its bounds.
    """
    where = f' ({source})' if source else ''
    if not isinstance(data, dict):
        raise CaseTypeError(f'case = {shown(data)} must be a dict (the parsed TOML)')
    _check_depth(data)
    _unknown(f'the case{where}', data, _TOP_KEYS)
    key = 'name' if 'name' in data else 'name (from the file name; set name = "..." in it)'
    cname = check_name(key, data.get('name', name), error=CaseError, type_error=CaseTypeError)
    desc = data.get('description', '')
    if not isinstance(desc, str):
        raise CaseError(f'description = {shown(desc)} must be a string')

    env_t = _table('environment', data.get('environment', {}))
    _unknown('[environment]', env_t, _ENV_KEYS)
    try:
        env = Environment(**{k: _num(f'environment.{k}', v) for k, v in env_t.items()})
    except ValueError as err:
        raise CaseError(str(err)) from None

    allowed = (*DESIGN_VARIABLES, *FIXED_PARAMETERS)
    des_t = _table('design', data.get('design', {}))
    _unknown('[design]', des_t, allowed)
    design_values = {k: _num(f'design.{k}', v, positive=True) for k, v in des_t.items()}
    try:
        design = make_design(design_values).as_dict()
    except ValueError as err:
        raise CaseError(f'[design]: {err}') from None

    dv_t = _table('design_variables', data.get('design_variables', {}))
    _unknown('[design_variables]', dv_t, DESIGN_VARIABLES)
    bounds = {}
    for k, spec in dv_t.items():
        spec = _table(f'design_variables.{k}', spec)
        _unknown(f'[design_variables.{k}]', spec, {'lower', 'upper'})
        for b in ('lower', 'upper'):
            if b not in spec:
                raise CaseError(f'design_variables.{k}.{b} is missing')
        lo = _num(f'design_variables.{k}.lower', spec['lower'], positive=True)
        hi = _num(f'design_variables.{k}.upper', spec['upper'], positive=True)
        _bounds(k, lo, hi, design[k])
        bounds[k] = (lo, hi)
    if not bounds:
        raise CaseError('[design_variables] must name at least one free design variable')

    con_t = _table('constraints', data.get('constraints', {}))
    _unknown('[constraints]', con_t, _CONSTRAINT_KEYS)
    configurational = con_t.get('configurational', True)
    if not isinstance(configurational, bool):
        raise CaseError(
            f'constraints.configurational = {shown(configurational)} must be true/false'
        )
    mass = _pair('constraints.mass', con_t['mass']) if 'mass' in con_t else None
    if mass is not None and mass[0] <= 0.0:
        raise CaseError(f'constraints.mass lower bound {mass[0]} kg must be > 0')
    ratios = {}
    design_cons = registry.by_name(registry.DESIGN_CONSTRAINTS)
    for k in _RATIOS:
        if k in con_t:
            lo, hi = _pair(f'constraints.{k}', con_t[k])
            q = design_cons[k]
            if not q.lower < lo <= hi < q.upper:
                raise CaseError(
                    f'constraints.{k} = [{lo}, {hi}] must lie inside ({q.lower:g}, {q.upper:g})'
                )
            ratios[k] = (lo, hi)
    turn = None
    if 'turn' in con_t:
        t = _table('constraints.turn', con_t['turn'])
        _unknown('[constraints.turn]', t, {'load_factor'})
        if 'load_factor' not in t:
            raise CaseError('constraints.turn.load_factor is missing')
        turn = _num('constraints.turn.load_factor', t['load_factor'])
        if turn < 1.0:
            raise CaseError(f'constraints.turn.load_factor = {turn} must be >= 1 (level turn)')
    maneuver = None
    if 'maneuver' in con_t:
        m = _table('constraints.maneuver', con_t['maneuver'])
        _unknown('[constraints.maneuver]', m, {'max_time', 'heading_change_deg', 'intervals'})
        if 'max_time' not in m:
            raise CaseError('constraints.maneuver.max_time is missing')
        maneuver = {
            'max_time': _num('constraints.maneuver.max_time', m['max_time'], positive=True),
            'heading_change_deg': _num(
                'constraints.maneuver.heading_change_deg',
                m.get('heading_change_deg', 40.0),
                positive=True,
            ),
        }
        if 'intervals' in m:
            maneuver['intervals'] = _int('constraints.maneuver.intervals', m['intervals'], 4)

    sweep = None
    if 'sweep' in data:
        sw = _table('sweep', data['sweep'])
        _unknown('[sweep]', sw, {'max_time'})
        times = sw.get('max_time')
        if not isinstance(times, list) or not times:
            raise CaseError('sweep.max_time must be a non-empty list of times in s')
        sweep = [_num(f'sweep.max_time[{k}]', t, positive=True) for k, t in enumerate(times)]
        if maneuver is None:
            raise CaseError('[sweep] needs [constraints.maneuver] (the sweep varies its max_time)')

    drv_t = _table('driver', data.get('driver', {}))
    _unknown('[driver]', drv_t, _DRIVER_KEYS)
    dname = drv_t.get('name', 'SLSQP')
    if not isinstance(dname, str) or dname not in DRIVERS:
        raise CaseError(
            f'driver.name = {shown(dname)} is not a known driver; allowed: {list(DRIVERS)}'
        )
    maxiter = _int('driver.maxiter', drv_t.get('maxiter', 200), 1)
    tol = _num('driver.tol', drv_t.get('tol', 1e-9), positive=True)
    ref = _num('driver.objective_ref', drv_t.get('objective_ref', 1.0e4), positive=True)
    drv = {'name': dname, 'maxiter': maxiter, 'tol': tol, 'objective_ref': ref}
    drv.update(_driver_options(dname, drv_t))

    case = Case(
        name=cname,
        description=desc,
        design=design,
        bounds=bounds,
        environment=env,
        configurational=configurational,
        mass_bounds=mass,
        ratio_bounds=ratios,
        turn_load_factor=turn,
        maneuver=maneuver,
        sweep=sweep,
        driver=drv,
        source=source,
    )
    _hard_limits(case)
    return case


def _hard_limits(case):
    """The sizes of a case (grid, sweep, samples) within their hard limits, else `CaseError`."""
    from scmdao.core.work import check_case_work

    try:
        check_case_work(case, hard_only=True)
    except InputError as err:
        raise CaseError(str(err)) from None


def load_case(path):
    """
    Read and validate a case file.

    Parameters
    ----------
    path : str or Path
        The TOML file (UTF-8).

    Returns
    -------
    Case
        The validated case.
    """
    if not isinstance(path, (str, os.PathLike)) or not isinstance(os.fspath(path), str):
        raise CaseTypeError(f'case file = {shown(path)} must be a path (a string or a Path)')
    if '\x00' in os.fspath(path) or not os.fspath(path):
        raise CaseError(f'case file {shown(os.fspath(path))} is not a path; allowed: a TOML file')
    path = Path(path)
    if path.is_dir():
        raise CaseError(f'case file {str(path)!r} is a directory; allowed: a TOML file')
    if not path.is_file():
        raise CaseError(f'case file {str(path)!r} does not exist')
    if path.stat().st_size > MAX_CASE_BYTES:
        raise CaseError(
            f'case file {str(path)!r} has {path.stat().st_size} bytes; allowed: at most '
            f'{MAX_CASE_BYTES} (a case file has a few thousand)'
        )
    try:
        text = path.read_bytes().decode('utf-8')
    except UnicodeDecodeError as err:
        raise CaseError(
            f'case file {str(path)!r} is not UTF-8 text (byte {err.start}); allowed: a TOML file'
        ) from None
    except OSError as err:
        raise CaseError(f'case file {str(path)!r} cannot be read: {err.strerror}') from None
    if '\x00' in text:
        raise CaseError(f'case file {str(path)!r} is binary, not TOML text')
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        m = re.search(r'at line (\d+)', str(err))
        lines = text.splitlines()
        at = ''
        if m and 0 < int(m.group(1)) <= len(lines):
            at = f': {lines[int(m.group(1)) - 1].strip()!r}'
        raise CaseError(f'case file {str(path)!r} is not valid TOML: {err}{at}') from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise CaseError(
            f'case file {str(path)!r} nests arrays or tables too deep to read; allowed: at most '
            f'{MAX_DEPTH} levels'
        ) from None
    return case_from_dict(data, name=path.stem, source=str(path))


def check_case(case):
    """
    Check a `Case` that may have been edited after it was loaded, before anything runs.

    `case_from_dict` validates a case file; this re-checks what an edit of the dataclass can
    break: the bounds (lower < upper, finite, start inside), the driver and its options.

    Parameters
    ----------
    case : Case
        The case.

    Raises
    ------
    CaseError
        Naming the field at fault and what is allowed.
    """
    if not isinstance(case, Case):
        raise CaseTypeError(f'case = {shown(case)} must be a scmdao Case (see load_case)')
    check_name('case.name', case.name, MAX_DERIVED_NAME_LENGTH, CaseError, CaseTypeError)
    if not isinstance(case.bounds, dict) or not case.bounds:
        raise CaseError(
            f'case.bounds = {shown(case.bounds)} must name at least one design variable'
        )
    for k, b in case.bounds.items():
        if k not in DESIGN_VARIABLES:
            raise CaseError(
                f'case.bounds names {shown(k)}, not a design variable; allowed: '
                f'{sorted(DESIGN_VARIABLES)}'
            )
        if not (isinstance(b, (list, tuple)) and len(b) == 2):
            raise CaseTypeError(
                f'case.bounds[{shown(k)}] = {shown(b)} must be a (lower, upper) pair'
            )
        lo = _num(f'design_variables.{k}.lower', b[0], positive=True)
        hi = _num(f'design_variables.{k}.upper', b[1], positive=True)
        _bounds(k, lo, hi, _num(f'design.{k}', case.design.get(k, lo), positive=True))
    drv = case.driver
    if not isinstance(drv, dict):
        raise CaseTypeError(f'case.driver = {shown(drv)} must be a dict')
    _unknown('case.driver', drv, _DRIVER_KEYS)
    name = drv.get('name')
    if not isinstance(name, str) or name not in DRIVERS:
        raise CaseError(
            f'driver.name = {shown(name)} is not a known driver; allowed: {list(DRIVERS)}'
        )
    _int('driver.maxiter', drv.get('maxiter', 200), 1)
    _num('driver.tol', drv.get('tol', 1e-9), positive=True)
    _num('driver.objective_ref', drv.get('objective_ref', 1.0e4), positive=True)
    _driver_options(name, drv)
    if case.maneuver is not None:
        _num('constraints.maneuver.max_time', case.maneuver.get('max_time'), positive=True)
    if case.sweep is not None:
        if case.maneuver is None:
            raise CaseError('[sweep] needs [constraints.maneuver] (the sweep varies its max_time)')
        for k, t in enumerate(case.sweep):
            _num(f'sweep.max_time[{k}]', t, positive=True)
    _hard_limits(case)
