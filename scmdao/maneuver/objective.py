"""
The objective of the maneuver NLP: J = T + w V(u), the final time and a tiny smoothing penalty.

V is the mean squared variation of the scaled controls between intervals (`control_variation`),
w is `CONTROL_SMOOTHING`.
"""

import casadi as ca

from scmdao.maneuver.scaling import U_SCALE

#: Weight of the control-variation penalty added to T / (10 s) in the NLP objective. The
#: minimum-time problem has singular arcs on which piecewise-constant controls chatter; this
#: tiny penalty picks the smoothest of the near-optimal controls. It moves T* by about 4e-6
#: relative on the nominal vehicle (docs/model.md, "Maneuver").
CONTROL_SMOOTHING = 1e-5


def control_variation(controls):
    """
    Mean squared variation of the scaled controls between intervals (the smoothing penalty).

    Parameters
    ----------
    controls : SX
        Controls of the intervals, (N_CONTROLS, N), physical units.

    Returns
    -------
    SX
        sum over controls and interval pairs of ((u_{i+1} - u_i) / scale)^2, over N.
    """
    du = controls[:, 1:] - controls[:, :-1]
    return ca.sum1(ca.sum2((du / U_SCALE[:, None]) ** 2)) / controls.shape[1]
