"""
Which limits of a solved maneuver bind.

Each documented limit, the extreme value the solution reaches and its multiplier; a limit is
either a bound of the decision vector (`bounds`) or a group of path rows (`path`).
"""

import numpy as np

from scmdao.dynamics.states import CONTROLS, STATES
from scmdao.maneuver.scaling import CONTROL_SCALE, STATE_SCALE

#: The bounds of the decision vector that enforce a documented limit: limit name ->
#: (``'control'`` for a field of `ControlLimits` or ``'state'`` for one of `ManeuverLimits`,
#: the quantities it bounds, the nodes or entries where it is a limit); the units are theirs.
BOUND_LIMITS = {
    'thrust_max': ('control', ('thrust',), slice(None)),
    'cavitator_angle_max': ('control', ('cavitator_angle',), slice(None)),
    'fin_angle_max': (
        'control',
        ('fin_angle_1', 'fin_angle_2', 'fin_angle_3', 'fin_angle_4'),
        slice(None),
    ),
    'depth_excursion': ('state', ('z',), slice(None)),
    # the roll is fixed at both ends: the limit holds at the interior nodes
    'max_roll': ('state', ('roll',), slice(1, -1)),
    'max_roll_rate': ('state', ('p',), slice(None)),
    'max_turn_rate': ('state', ('q', 'r'), slice(None)),
}


def _bound_entries(layout, kind, names, nodes):
    """Indices in x and scales of the entries of x that a limit bounds."""
    rows, scales = [], []
    for k in names:
        if kind == 'control':
            r, s = layout.control_entries(k)[nodes], CONTROL_SCALE[k]
        else:
            r, s = layout.state_entries(k)[nodes], STATE_SCALE[k]
        rows.append(r)
        scales.append(np.full(len(r), s))
    return np.concatenate(rows), np.concatenate(scales)


def limit_activity(layout, limits, constraints, path_rows, result):
    """
    Each documented limit, the extreme value reached, and the multiplier where it binds.

    Parameters
    ----------
    layout : DecisionLayout
        The layout of the decision vector.
    limits : ManeuverLimits
        The limits of the NLP.
    constraints : sequence of PathConstraint
        The path-constraint table.
    path_rows : slice
        The rows of the path constraints in g (point after point).
    result : ManeuverResult
        A solution.

    Returns
    -------
    dict
        Limit name -> ``{'limit', 'extreme', 'units', 'multiplier'}``, as
        `ManeuverNLP.limit_activity` documents.
    """
    x = result.vector
    lam_x, lam_g = result.multipliers
    out = {}
    for name, (kind, names, nodes) in BOUND_LIMITS.items():
        value = getattr(limits.controls if kind == 'control' else limits, name)
        units = (CONTROLS if kind == 'control' else STATES)[names[0]][0]
        rows, scale = _bound_entries(layout, kind, names, nodes)
        v = np.abs(x[rows] * scale)
        k = int(np.argmax(v))
        near = np.abs(v - value) <= 1e-6 * max(1.0, value)
        out[name] = {
            'limit': float(value),
            'extreme': float(v[k]),
            'units': units,
            'multiplier': float(np.abs(lam_x[rows][near]).max()) if near.any() else 0.0,
        }
    n_path = len(constraints)
    g_rows = np.arange(path_rows.start, path_rows.stop).reshape((-1, n_path))
    values = result.margins_by_row
    groups = {}
    for i, c in enumerate(constraints):
        groups.setdefault(c.limit, []).append(i)
    for name, idx in groups.items():
        cons = [constraints[i] for i in idx]
        lo = np.array([c.lower for c in cons])[:, None]
        hi = np.array([c.upper for c in cons])[:, None]
        v = values[idx]
        dist = np.minimum(v - lo, hi - v)  # >= 0 inside
        j = np.unravel_index(int(np.argmin(dist)), dist.shape)
        bound = hi[j[0], 0] if hi[j[0], 0] - v[j] <= v[j] - lo[j[0], 0] else lo[j[0], 0]
        tol = 1e-6 * max(1.0, abs(bound)) if np.isfinite(bound) else 0.0
        near = dist <= tol
        rows = g_rows[:, idx].T
        out[name] = {
            'limit': float(bound),
            'extreme': float(v[j]),
            'units': cons[0].units,
            'multiplier': float(np.abs(lam_g[rows[near]]).max()) if near.any() else 0.0,
        }
        if all(c.squared for c in cons):  # the rows are squares of the documented quantity
            row = out[name]
            row['limit'], row['extreme'] = np.sqrt(row['limit']), np.sqrt(max(row['extreme'], 0))
            row['units'] = cons[0].units.removesuffix('**2')
    return out
