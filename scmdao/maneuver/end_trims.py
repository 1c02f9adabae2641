"""
The end conditions of the maneuver: a level trim at the design speed at both ends.

The first node is a level trim at heading 0 with its own trim controls (``u_start``), at the
origin; the last node is a level trim at heading chi with its own trim controls (``u_end``),
wings level. The trims are imposed as the trim residuals of SPEC 6 (`trim.residuals`), so they
are exact trims of the same model; the fixed positions, roll and heading are bounds on the end
states (`fix_end_states`), and the final heading is the row y_yaw(T) - chi = 0.
"""

import casadi as ca
import numpy as np

from scmdao.dynamics.states import CONTROL_INDEX, CONTROL_NAMES, STATE_INDEX
from scmdao.maneuver.scaling import TRIM_RESIDUAL_SCALE
from scmdao.trim.residuals import TRIM_RESIDUALS, TRIM_UNKNOWNS, trim_residuals

#: The states among the trim unknowns (all but the position), in trim-unknown order.
TRIM_STATES = tuple(k for k in TRIM_UNKNOWNS if k in STATE_INDEX)
#: The trim residuals imposed at each end: all but the 13th (zero sideslip), which is implied
#: there, because the roll is fixed at zero and the velocity residual then gives v = 0 already:
#: keeping both rows would make the constraint Jacobian rank-deficient.
END_TRIM_RESIDUALS = tuple(k for k in TRIM_RESIDUALS if k != 'sideslip')
#: States fixed to zero at the first node (the start is at the origin, wings level, heading 0).
START_FIXED = ('x', 'y', 'z', 'roll', 'yaw')
#: States fixed to zero at the last node (wings level).
END_FIXED = ('roll',)

_TRIM_INDEX = {k: i for i, k in enumerate(TRIM_UNKNOWNS)}
_RESIDUAL_INDEX = {k: i for i, k in enumerate(TRIM_RESIDUALS)}


def trim_rows(vehicle, speed, state, controls, heading):
    """
    The scaled trim residuals of one end node.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (on the NLP parameters).
    speed : SX
        Design speed V (m/s).
    state : SX
        The N_STATES states of the node, physical units.
    controls : SX
        The trim controls of that end.
    heading : float or SX
        The heading of the trim (rad).

    Returns
    -------
    SX
        The `END_TRIM_RESIDUALS`, each over its `TRIM_RESIDUAL_SCALE`.
    """
    z = [state[STATE_INDEX[k]] for k in TRIM_STATES] + [
        controls[CONTROL_INDEX[k]] for k in CONTROL_NAMES
    ]
    r = trim_residuals(vehicle, speed, 0.0, z, heading=heading)
    return ca.vertcat(*[r[_RESIDUAL_INDEX[k]] / TRIM_RESIDUAL_SCALE[k] for k in END_TRIM_RESIDUALS])


def final_heading_row(states, heading_change):
    """The row yaw(T) - chi (rad), zero when the maneuver ends at the commanded heading."""
    return states[STATE_INDEX['yaw'], states.shape[1] - 1] - heading_change


def fix_end_states(lower, upper):
    """
    Set the bounds of the fixed end states to zero, in place.

    Parameters
    ----------
    lower, upper : ndarray
        Physical bounds of the states at the nodes, (N_STATES, N + 1).
    """
    for k in START_FIXED:
        lower[STATE_INDEX[k], 0] = upper[STATE_INDEX[k], 0] = 0.0
    for k in END_FIXED:
        lower[STATE_INDEX[k], -1] = upper[STATE_INDEX[k], -1] = 0.0


def trim_states(unknowns):
    """
    The states of a trim, from its unknowns.

    Parameters
    ----------
    unknowns : array_like
        The 15 trim unknowns in `TRIM_UNKNOWNS` order.

    Returns
    -------
    dict
        State name -> value, for the `TRIM_STATES`.
    """
    z = np.asarray(unknowns, dtype=float)
    return {k: z[_TRIM_INDEX[k]] for k in TRIM_STATES}


def trim_controls(unknowns):
    """The controls of a trim, in control-vector order, from its 15 unknowns."""
    z = np.asarray(unknowns, dtype=float)
    return z[[_TRIM_INDEX[k] for k in CONTROL_NAMES]]
