"""
Read a map back from its recorder file(s): one grid of every quantity, serial or MPI alike.

A serial map writes ``cases.sql``; a map run on K MPI ranks with ``run_parallel`` writes
``cases.sql_0`` ... ``cases.sql_<K-1>`` and ``cases.sql_meta``. `read_map` takes either the
file name or the common stem and puts every case at its grid point by its sample number (the
case name ends in ``|<k>``; sample ``k = i * nx + j``), so that a parallel map reads back exactly
as the serial one. Nothing else is read: the grid, the map variables and the T_max limits are
all in the recorded cases.

A map continued with ``--resume`` keeps the recorder of each interrupted run as
``DIR/cases.part<k>.sql`` (or its per-rank files ``cases.part<k>.sql_<rank>``) and records the
points it evaluates in a new ``DIR/cases.sql``: `read_map` of ``DIR/cases.sql`` reads every part
with it, so that the resumed map reads back as the uninterrupted one.
"""

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scmdao.config import registry
from scmdao.core.recording import case_iteration, open_reader, read_identity, recorder_files
from scmdao.geometry.design import DESIGN_VARIABLES

#: Where each map point's failed analysis is named in its message, and what it is called.
FAILURE_KINDS = {
    'level_trim': 'level trim failed',
    'maneuver': 'maneuver failed',
    'turn_trim': 'turn trim failed',
}
_GRID_FIELDS = {
    'range': 'range',
    'thrust': 'level_trim.thrust',
    'mass': 'mass',
    'maneuver_time': 'maneuver_time',
    'planing_depth': 'level_trim.planing_depth',
    'cavitator_angle': 'level_trim.cavitator_angle',
}
#: How far a constraint read at a solved trim may be off its bound (the trim NLP meets its rows
#: to this); the design's own constraints are read exactly.
TRIM_TOLERANCE = 1e-9


@dataclass(frozen=True)
class MapConstraint:
    """
    One bound of a constraint of a map's feasibility, on the worst entry of its recorded value.

    Attributes
    ----------
    quantity : Quantity
        Its registry entry.
    variable : str
        The recorded (promoted) name of its value.
    key : str
        Its grid in `read_map`: the name (a scalar with one bound), else ``<name>_min`` for
        the lower bound and ``<name>_max`` for the upper; ``turn_`` before it at the turn.
    side : str
        ``'lower'`` (the grid holds the smallest entry) or ``'upper'`` (the largest).
    bound : float
        The bound of the grid (0 for a bound given per entry: the grid is then the margin).
    tolerance : float
        How far off the bound a point still meets it.
    condition : str
        Where it applies: ``registry.VEHICLE``, ``registry.LEVEL_TRIM`` or ``registry.TURN_TRIM``.
    configurational : bool
        One of `registry.CONFIGURATIONAL` (drawn on the range map), not a design constraint.
    """

    quantity: registry.Quantity
    variable: str
    key: str
    side: str
    bound: float
    tolerance: float
    condition: str
    configurational: bool

    def worst(self, value):
        """The grid value of one recorded value: its worst entry (or margin) for this bound."""
        v = np.asarray(value, dtype=float).ravel()
        b = getattr(self.quantity, self.side)
        if isinstance(b, tuple):
            v = v - np.asarray(b) if self.side == 'lower' else np.asarray(b) - v
            return float(np.min(v))
        return float(np.min(v) if self.side == 'lower' else np.max(v))

    def holds(self, grid):
        """Where a grid of this bound meets it (False where NaN)."""
        if isinstance(getattr(self.quantity, self.side), tuple):
            return grid >= -self.tolerance
        if self.side == 'lower':
            return grid >= self.bound - self.tolerance
        return grid <= self.bound + self.tolerance


def _bounds(q, variable, condition, tolerance):
    lower, upper = (q.equals, q.equals) if q.equals is not None else (q.lower, q.upper)
    sides = [(side, b) for side, b in (('lower', lower), ('upper', upper)) if b is not None]
    prefix = 'turn_' if condition == registry.TURN_TRIM else ''
    configurational = q.name in registry.by_name(registry.CONFIGURATIONAL)
    for side, b in sides:
        one = q.shape == 1 and len(sides) == 1
        suffix = '' if one else ('_min' if side == 'lower' else '_max')
        bound = 0.0 if isinstance(b, tuple) else float(b)
        key = f'{prefix}{q.name}{suffix}'
        yield MapConstraint(q, variable, key, side, bound, tolerance, condition, configurational)


def map_constraints(has_turn=True):
    """
    The constraints of a map's feasibility, from the registry as it is now.

    A map's trims are solved (`TrimSolve`), so a map checks what the study imposes: the
    configurational constraints (`registry.CONFIGURATIONAL`) on the vehicle and at the level
    trim, the design constraints that no case file bounds (the fin station), and, with a turn,
    the configurational constraints at the turn trim. A constraint added at run time
    (`scmdao.trim.constraints.add_constraint`, docs/tutorial.md) is one of them. A vehicle
    constraint that the solved trim reports too (S22) is read at the level trim, so that a point
    without a level trim has none.

    Parameters
    ----------
    has_turn : bool
        The map has a turn trim.

    Returns
    -------
    list of MapConstraint
        The vehicle's, the level trim's, the design's, then the turn's.
    """
    level, turn = registry.LEVEL_TRIM, registry.TURN_TRIM
    solved = registry.by_name(registry.applying(registry.CONFIGURATIONAL, registry.TRIM_SOLVE))
    out = []
    for q in registry.applying(registry.CONFIGURATIONAL, registry.VEHICLE):
        at_trim = q.name in solved
        variable = f'{level}.{q.name}' if at_trim else q.name
        out += _bounds(q, variable, registry.VEHICLE, TRIM_TOLERANCE if at_trim else 0.0)
    for q in registry.trim_constraints(level):
        out += _bounds(q, f'{level}.{q.name}', level, TRIM_TOLERANCE)
    for q in registry.DESIGN_CONSTRAINTS:
        if q.name not in registry.CASE_BOUNDED:
            out += _bounds(q, q.name, registry.VEHICLE, 0.0)
    if has_turn:
        for q in registry.trim_constraints(turn):
            out += _bounds(q, f'{turn}.{q.name}', turn, TRIM_TOLERANCE)
    return out


#: The grid arrays of `read_map` that hold solver values (what a serial and a parallel map of
#: the same grid must agree on).
COMPARED_FIELDS = (
    'range',
    'thrust',
    'maneuver_time',
    'cavity_clearance',
    'fin_immersion_min',
    'planing_margin',
    'turn_thrust',
)


def _reason(msg):
    lines = [ln.strip() for ln in (msg or '').strip().splitlines() if ln.strip()]
    return lines[-1] if lines else ''


def _failure_kind(reason):
    for key, kind in FAILURE_KINDS.items():
        if f"'{key}'" in reason:
            return kind
    return 'analysis failed'


def is_map_recording(path):
    """True if the recorder file (or its per-rank files) holds the cases of a map."""
    try:
        f = recorder_files(path)[0]
    except FileNotFoundError:
        return False
    cases = open_reader(f).list_cases('driver', recurse=False, out_stream=None)
    return bool(cases) and 'MapDriver|' in cases[0]


def map_recorder_stems(path):
    """
    The recorders of a map: the parts of its interrupted runs, then ``path`` itself.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` of a map (serial, or the stem of the per-rank files).

    Returns
    -------
    list of Path
        ``DIR/cases.part<k>.sql`` by k (each a file or the stem of per-rank files; only for a
        ``path`` named ``cases.sql``), then ``path`` if it or its per-rank files exist.
    """
    path = Path(path)
    parts = {}
    if path.name == 'cases.sql':
        for p in path.parent.glob('cases.part*.sql*'):
            m = re.fullmatch(r'cases\.part(\d+)\.sql(_\d+|_meta)?', p.name)
            if m:
                parts[int(m.group(1))] = path.parent / f'cases.part{m.group(1)}.sql'
    stems = [parts[k] for k in sorted(parts)]
    try:
        recorder_files(path)
        stems.append(path)
    except FileNotFoundError:
        if not stems:
            raise
    return stems


def map_files(path):
    """Every recorder file of a map (`map_recorder_stems`, each resolved to its files)."""
    return [f for stem in map_recorder_stems(path) for f in recorder_files(stem)]


def read_points(path):
    """
    The recorded points of a map, complete or not, from all its recorder files.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` of a map (its parts, `map_recorder_stems`, are read with it).

    Returns
    -------
    tuple
        ``(points, files)``: ``{sample number: case}`` (successful and failed points alike)
        and the files read.

    Raises
    ------
    ValueError
        If a case is no map point, a sample is recorded twice, or the parts hold different
        cases.
    """
    stems = map_recorder_stems(path)
    hashes = {}
    for stem in stems:
        h = read_identity(stem).get('case_hash')
        if h is not None:
            hashes[str(stem)] = h
    if len(set(hashes.values())) > 1:
        raise ValueError(f'the recorders of this map hold different cases: {hashes}')
    files = [f for stem in stems for f in recorder_files(stem)]
    points = {}
    for f in files:
        reader = open_reader(f)
        for cname in reader.list_cases('driver', recurse=False, out_stream=None):
            k = case_iteration(cname)
            if k < 0:
                raise ValueError(f'case {cname!r} in {f} is not a map point (no |<sample> suffix)')
            if k in points:
                raise ValueError(f'sample {k} recorded twice ({cname}) in {files}')
            points[k] = reader.get_case(cname)
    return points, files


def read_map(path):
    """
    Assemble a recorded map on its grid.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` of a map (serial, or the stem of the per-rank files).

    Returns
    -------
    dict
        ``x``, ``y`` (grid vectors), ``x_name``, ``y_name``, ``max_time`` (the T_max limits),
        arrays of shape (ny, nx) for ``range``, ``thrust``, ``maneuver_time`` and each bound
        of the recorded `map_constraints` (its ``key``: ``cavity_clearance``,
        ``fin_immersion_min``, ``planing_margin``, ``fin_root_margin_min``, ...),
        ``maneuver_margin`` (ny, nx, k), the booleans ``failed``, ``converged`` (level trim),
        ``maneuver_ok``, ``config_feasible`` (every constraint on the vehicle and at the level
        trim), ``turn_feasible`` (every constraint at the turn), ``feasible`` (ny, nx, k: all
        constraints with T_mocp <= T_max[k]), ``constraints`` (the `MapConstraint` list),
        ``failures`` (list of dicts: sample, i, j, kind, reason), ``n_files`` and ``files``
        (with the parts of a resumed map).
    """
    points, files = read_points(path)
    if not points:
        raise ValueError(f'no map points recorded in {[str(f) for f in files]}')
    first = points[min(points)]
    names = [n for n in DESIGN_VARIABLES if n in first.inputs or n in first.outputs]
    values = {n: np.array([float(points[k][n][0]) for k in sorted(points)]) for n in names}
    varying = [n for n in names if np.unique(values[n]).size > 1]
    if len(varying) != 2:
        raise ValueError(f'a map varies two design variables; these recorded cases vary {varying}')
    order = sorted(points)
    # x varies fastest: it changes between samples 0 and 1
    x_name = varying[0] if values[varying[0]][0] != values[varying[0]][1] else varying[1]
    y_name = varying[1] if x_name == varying[0] else varying[0]
    x, y = np.unique(values[x_name]), np.unique(values[y_name])
    if values[y_name][0] > values[y_name][-1]:
        y = y[::-1]
    if values[x_name][0] > values[x_name][-1]:
        x = x[::-1]
    nx, ny = (int(v) for v in np.asarray(first['grid_shape']).ravel())
    missing = sorted(set(range(nx * ny)) - set(order))
    if missing or (x.size, y.size) != (nx, ny):
        raise ValueError(
            f'{len(order)} points recorded in {[str(f) for f in files]} for a {nx} x {ny} grid: '
            f'the map is incomplete (samples missing: {missing[:20]}'
            f'{" ..." if len(missing) > 20 else ""})'
        )
    shape = (ny, nx)
    max_time = np.atleast_1d(np.asarray(first['max_time'], float))
    has_turn = 'turn_trim.thrust' in first.outputs
    # the registry's constraints that this map recorded (one added after it was made is not)
    constraints = [c for c in map_constraints(has_turn) if c.variable in first.outputs]
    out = {k: np.full(shape, np.nan) for k in _GRID_FIELDS}
    out.update({c.key: np.full(shape, np.nan) for c in constraints})
    out['maneuver_margin'] = np.full((*shape, max_time.size), np.nan)
    out['failed'] = np.zeros(shape, bool)
    out['turn_thrust'] = np.full(shape, np.nan)
    failures = []
    for k in order:
        c = points[k]
        i, j = divmod(k, nx)
        for key, var in _GRID_FIELDS.items():
            out[key][i, j] = float(np.asarray(c[var]).ravel()[0])
        for con in constraints:
            out[con.key][i, j] = con.worst(c[con.variable])
        out['maneuver_margin'][i, j] = np.asarray(c['maneuver_margin'], float)
        if has_turn:
            out['turn_thrust'][i, j] = float(c['turn_trim.thrust'][0])
        if not c.success:
            out['failed'][i, j] = True
            reason = _reason(c.msg)
            failures.append(
                {'sample': k, 'i': i, 'j': j, 'kind': _failure_kind(reason), 'reason': reason}
            )
    with np.errstate(invalid='ignore'):
        out['converged'] = np.isfinite(out['thrust'])
        out['maneuver_ok'] = np.isfinite(out['maneuver_time'])
        out['config_feasible'] = out['converged'].copy()
        out['turn_feasible'] = np.ones(shape, bool)
        for con in constraints:
            met = con.holds(out[con.key])
            if con.condition == registry.TURN_TRIM:
                out['turn_feasible'] &= met
            else:
                out['config_feasible'] &= met
        base = out['config_feasible'] & out['turn_feasible']
        out['feasible'] = base[..., None] & (out['maneuver_margin'] >= 0.0)
    out.update(
        x=x,
        y=y,
        x_name=x_name,
        y_name=y_name,
        max_time=max_time,
        has_turn=has_turn,
        constraints=constraints,
        failures=failures,
        files=[str(f) for f in files],
        n_files=len(files),
    )
    return out


def best_point(data, mask):
    """
    The point of largest range among the grid points where ``mask`` holds.

    Parameters
    ----------
    data : dict
        Output of `read_map`.
    mask : ndarray of bool
        Shape (ny, nx).

    Returns
    -------
    dict or None
        ``i``, ``j``, the two map variables, ``range``, ``maneuver_time``; None if no point.
    """
    if not mask.any():
        return None
    r = np.where(mask, data['range'], -np.inf)
    i, j = np.unravel_index(np.argmax(r), r.shape)
    return {
        'i': int(i),
        'j': int(j),
        data['x_name']: float(data['x'][j]),
        data['y_name']: float(data['y'][i]),
        'range': float(data['range'][i, j]),
        'maneuver_time': float(data['maneuver_time'][i, j]),
    }


def best_points(data):
    """
    The best recorded points: the unconstrained optimum and the best point for each T_max.

    Parameters
    ----------
    data : dict
        Output of `read_map`.

    Returns
    -------
    dict
        ``unconstrained``: the point of largest range that meets every constraint but the
        maneuver's; ``by_max_time``: for each T_max, the point of largest range that meets all.
        Each is ``None`` or a dict with ``x``, ``y``, ``range``, ``maneuver_time``, ``i``, ``j``.
    """
    base = data['config_feasible'] & data['turn_feasible']
    return {
        'unconstrained': best_point(data, base),
        'by_max_time': {
            float(t): best_point(data, data['feasible'][..., k])
            for k, t in enumerate(data['max_time'])
        },
    }
