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
from pathlib import Path

import numpy as np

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
    'cavity_clearance': 'level_trim.cavity_clearance',
    'planing_margin': 'level_trim.planing_margin',
    'planing_depth': 'level_trim.planing_depth',
    'cavitator_angle': 'level_trim.cavitator_angle',
}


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
        arrays of shape (ny, nx) for ``range``, ``thrust``, ``maneuver_time`` and the
        configurational quantities, ``maneuver_margin`` (ny, nx, k), the booleans
        ``failed``, ``converged`` (level trim), ``maneuver_ok``, ``config_feasible`` (level
        flight S22, S23, S25 and the fin station), ``turn_feasible``, ``feasible`` (ny, nx, k:
        all constraints with T_mocp <= T_max[k]), ``failures`` (list of dicts: sample, i, j,
        kind, reason), ``n_files`` and ``files`` (with the parts of a resumed map).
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
    out = {k: np.full(shape, np.nan) for k in _GRID_FIELDS}
    out['fin_immersion_min'] = np.full(shape, np.nan)
    out['fin_root_margin_min'] = np.full(shape, np.nan)
    out['maneuver_margin'] = np.full((*shape, max_time.size), np.nan)
    out['failed'] = np.zeros(shape, bool)
    has_turn = 'turn_trim.thrust' in first.outputs
    out['turn_feasible'] = np.ones(shape, bool) if not has_turn else np.zeros(shape, bool)
    out['turn_thrust'] = np.full(shape, np.nan)
    failures = []
    for k in order:
        c = points[k]
        i, j = divmod(k, nx)
        for key, var in _GRID_FIELDS.items():
            out[key][i, j] = float(np.asarray(c[var]).ravel()[0])
        out['fin_immersion_min'][i, j] = float(np.min(c['level_trim.fin_immersion']))
        out['fin_root_margin_min'][i, j] = float(np.min(c['fin_root_margin']))
        out['maneuver_margin'][i, j] = np.asarray(c['maneuver_margin'], float)
        if has_turn:
            out['turn_thrust'][i, j] = float(c['turn_trim.thrust'][0])
            out['turn_feasible'][i, j] = bool(
                np.min(c['turn_trim.fin_immersion']) >= -1e-9
                and c['turn_trim.planing_margin'][0] <= 1e-9
            )
        if not c.success:
            out['failed'][i, j] = True
            reason = _reason(c.msg)
            failures.append(
                {'sample': k, 'i': i, 'j': j, 'kind': _failure_kind(reason), 'reason': reason}
            )
    with np.errstate(invalid='ignore'):
        out['converged'] = np.isfinite(out['thrust'])
        out['maneuver_ok'] = np.isfinite(out['maneuver_time'])
        out['config_feasible'] = (
            out['converged']
            & (out['fin_immersion_min'] >= -1e-9)
            & (out['cavity_clearance'] <= 1e-9)
            & (out['planing_margin'] <= 1e-9)
            & (out['fin_root_margin_min'] >= 0.0)
        )
        base = out['config_feasible'] & out['turn_feasible']
        out['feasible'] = base[..., None] & (out['maneuver_margin'] >= 0.0)
    out.update(
        x=x,
        y=y,
        x_name=x_name,
        y_name=y_name,
        max_time=max_time,
        has_turn=has_turn,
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
