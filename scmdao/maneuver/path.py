"""
The path constraints of the maneuver: one table of what they are, their units, scale and bounds.

Each constraint is evaluated on a state y (the 12 states) as a physical quantity; the NLP row is
that value divided by its reference ``ref`` (the registry's ``ocp_ref``), and its bounds are
the physical bounds divided by the same ``ref``. Rows and bounds are therefore scaled in this
one place, and the limits in force are exactly the limits of `ManeuverLimits`
(tests/maneuver/test_maneuver_limits.py shows each active at its documented value).
"""

from dataclasses import dataclass

import numpy as np

from scmdao.config import registry
from scmdao.core import backend as bk
from scmdao.dynamics.loads import loads
from scmdao.dynamics.states import N_CONTROLS, STATE_INDEX
from scmdao.trim.constraints import as_list, constraint_values


@dataclass(frozen=True)
class PathConstraint:
    """
    One path constraint of the maneuver.

    Attributes
    ----------
    name : str
        Name (the key in ``ManeuverResult.margins``).
    units : str
        Units of the physical value.
    ref : float
        Reference magnitude: the NLP row is value / ref (and so are its bounds).
    lower, upper : float
        Physical bounds of the value (-inf / inf where open).
    desc : str
        What it is.
    limit : str
        The documented limit it enforces (a field of `ManeuverLimits`, or the name of an
        S22/S23 condition), the key of `ManeuverNLP.limit_activity`.
    squared : bool
        The row is the square of the documented quantity (``limit_form = 'square'``): the
        reports give its square root, in units without the ``**2``.
    """

    name: str
    units: str
    ref: float
    lower: float
    upper: float
    desc: str
    limit: str
    squared: bool = False


def path_constraints(limits):
    """
    The path constraints of a maneuver, in row order.

    Parameters
    ----------
    limits : ManeuverLimits
        The limits.

    Returns
    -------
    tuple of PathConstraint
        Four fin immersions, cavity clearance, planing margin, body incidence, sideslip angle,
        the relative speed change and the (squared) rotation of the body axis over the cavity
        memory time of the afterbody.
    """
    # the configurational constraints of the registry that apply along the path, then the
    # maneuver's own limits
    rows = [
        PathConstraint(
            element,
            q.units,
            q.ocp_scale,
            -np.inf if q.lower is None else q.lower,
            np.inf if q.upper is None else q.upper,
            desc,
            q.limit,
        )
        for q in registry.applying(registry.CONFIGURATIONAL, registry.MANEUVER_PATH)
        for element, desc in zip(q.elements, q.element_desc)
    ]
    for q in registry.applying(registry.MANEUVER_LIMITS, registry.MANEUVER_PATH):
        bound = getattr(limits, q.limit)
        if q.limit_form == 'band':
            ref, lower, upper = q.ocp_scale, -bound, bound
        elif q.limit_form == 'square':
            ref, lower, upper = bound**2, -np.inf, bound**2
        else:
            raise ValueError(f'{q.name}: a maneuver limit needs a limit_form, one of band, square')
        squared = q.limit_form == 'square'
        rows.append(
            PathConstraint(q.name, q.units or '-', ref, lower, upper, q.desc, q.limit, squared)
        )
    return tuple(rows)


def path_values(vehicle, state, speed, limits):
    """
    The physical values of the path constraints at one state (floats or CasADi symbols).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    state : sequence
        The 12 states.
    speed : float or expression
        Design speed V (m/s).
    limits : ManeuverLimits
        The limits (for the S25 ratio).

    Returns
    -------
    tuple
        ``(values, planing_depth)``: the values in `path_constraints` order, and h_p (m).
    """
    ld = loads(vehicle, state, [0.0] * N_CONTROLS)
    u, v, w = (state[STATE_INDEX[k]] for k in ('u', 'v', 'w'))
    q, r = state[STATE_INDEX['q']], state[STATE_INDEX['r']]
    # memory time of the afterbody section, tau_a = x_a / |v|: the body axis turns by
    # |w_perp| tau_a while the cavity there keeps the position it was formed at
    tau_a_sq = vehicle.afterbody_x**2 / (u * u + v * v + w * w)
    configurational = constraint_values(vehicle, ld, registry.MANEUVER_PATH, limits)
    shapes = {q.name: q.shape for q in registry.CONFIGURATIONAL}
    values = [v for n, value in configurational.items() for v in as_list(value, shapes[n])]
    own = {'u': u, 'v': v, 'w': w, 'q': q, 'r': r, 'tau_a_sq': tau_a_sq, 'speed': speed}
    values += [
        EXPRESSIONS[c.name](own)
        for c in registry.applying(registry.MANEUVER_LIMITS, registry.MANEUVER_PATH)
    ]
    return values, ld['planing_depth']


#: The maneuver's own path quantities (`registry.MANEUVER_LIMITS`, same names) as functions of
#: the body velocities u, v, w (m/s), rates q, r (rad/s), the afterbody's squared memory time
#: tau_a_sq (s^2) and the design speed (m/s).
EXPRESSIONS = {
    'incidence': lambda s: bk.atan2(s['w'], s['u']),
    'sideslip_angle': lambda s: bk.atan2(s['v'], s['u']),
    'speed_change': lambda s: (
        bk.sqrt(s['u'] * s['u'] + s['v'] * s['v'] + s['w'] * s['w']) / s['speed'] - 1.0
    ),
    'memory_rotation_squared': lambda s: (s['q'] * s['q'] + s['r'] * s['r']) * s['tau_a_sq'],
}


def margins(constraints, values):
    """
    The path-constraint values by name, as `ManeuverResult.margins` reports them.

    Parameters
    ----------
    constraints : sequence of PathConstraint
        The table.
    values : ndarray
        Values, shape (len(constraints), n_points), physical units.

    Returns
    -------
    dict
        ``fin_immersion`` (4, n_points), then one entry per other row by its name; a squared
        row (``memory_rotation_squared``) is reported as its square root, without ``_squared``
        (``memory_rotation``, rad).
    """
    v = np.asarray(values, dtype=float)
    names = [c.name for c in constraints]
    fins = [i for i, n in enumerate(names) if n.startswith('fin_immersion_')]
    out = {'fin_immersion': v[fins]}
    for i, c in enumerate(constraints):
        if i in fins:
            continue
        if c.squared:
            out[c.name.removesuffix('_squared')] = np.sqrt(np.maximum(v[i], 0.0))
        else:
            out[c.name] = v[i]
    return out


def violation(constraints, values):
    """
    Worst violation of the path constraints (0 when all hold), in their physical units.

    Parameters
    ----------
    constraints : sequence of PathConstraint
        The table.
    values : ndarray
        Values, shape (len(constraints), n_points).

    Returns
    -------
    float
        max over rows and points of max(lower - value, value - upper, 0).
    """
    v = np.asarray(values, dtype=float)
    lo = np.array([c.lower for c in constraints])[:, None]
    hi = np.array([c.upper for c in constraints])[:, None]
    return float(max(0.0, np.max(lo - v), np.max(v - hi)))
