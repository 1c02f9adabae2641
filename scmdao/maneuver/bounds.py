"""
Bounds of the maneuver's decision vector.

The state magnitude limits, the fixed end states, the control limits and the range of the final
time.

Only design-independent limits are bounds; every limit that depends on the design is a
constraint row (path constraints, end trims), so that the envelope theorem gives the design
derivatives of T* from the multipliers (see `transcription`).
"""

import numpy as np

from scmdao.dynamics.states import N_STATES, STATE_INDEX
from scmdao.maneuver.end_trims import fix_end_states


def state_limits(limits):
    """
    Magnitude bounds of the states (symmetric).

    Parameters
    ----------
    limits : ManeuverLimits
        The limits.

    Returns
    -------
    dict
        State name -> bound |y| <= bound (SI units); the states not named are free.
    """
    return {
        'z': limits.depth_excursion,
        'roll': limits.max_roll,
        'pitch': 1.2,  # away from the Euler-angle singularity at 90 deg; never active
        'yaw': 2 * np.pi,
        'u': 400.0,
        'v': 60.0,
        'w': 60.0,
        'p': limits.max_roll_rate,
        'q': limits.max_turn_rate,
        'r': limits.max_turn_rate,
    }


#: Lower bound of the axial velocity u (m/s): the vehicle always moves forward.
MIN_AXIAL_SPEED = 1.0


def decision_bounds(layout, limits):
    """
    The scaled bounds of the decision vector.

    Parameters
    ----------
    layout : DecisionLayout
        The layout of x.
    limits : ManeuverLimits
        The limits.

    Returns
    -------
    tuple of ndarray
        ``(lbx, ubx)``.
    """
    n = layout.intervals
    hi = np.full(N_STATES, np.inf)
    for name, value in state_limits(limits).items():
        hi[STATE_INDEX[name]] = value
    lo = -hi
    lo[STATE_INDEX['u']] = MIN_AXIAL_SPEED
    lo, hi = np.tile(lo[:, None], (1, n + 1)), np.tile(hi[:, None], (1, n + 1))
    fix_end_states(lo, hi)
    lo_u, hi_u = limits.controls.bounds()
    lbx = layout.pack(lo, np.tile(lo_u[:, None], (1, n)), lo_u, lo_u, limits.min_time)
    ubx = layout.pack(hi, np.tile(hi_u[:, None], (1, n)), hi_u, hi_u, limits.max_time)
    return lbx, ubx
