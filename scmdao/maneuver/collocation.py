"""
The collocation constraints of the transcription (SPEC S16).

The equations of motion hold on each interval: on interval i of length h, with the
piecewise-constant control u_i, f((y_{i+1} - y_i) / h, y_m, u_i) = 0, with
y_m = (y_i + y_{i+1}) / 2 (``'midpoint'``, the default) or y_m = y_{i+1} (any other scheme name:
backward Euler). Each residual is divided by the reference scale of its state's equation
(`scaling.RESIDUAL_SCALE`).
"""

import casadi as ca

from scmdao.dynamics.eom import implicit
from scmdao.dynamics.states import N_CONTROLS, N_STATES
from scmdao.maneuver.scaling import RES_SCALE


def interval_function(vehicle, p, scheme='midpoint'):
    """
    The scaled residual of one interval as a CasADi function.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle, built on the NLP parameters ``p``.
    p : SX
        The NLP parameters.
    scheme : str
        ``'midpoint'`` (implicit midpoint rule); any other value evaluates f at the interval's
        end (backward Euler).

    Returns
    -------
    casadi.Function
        ``interval(y_a, y_b, u, h, p)`` -> the N_STATES scaled residuals, for the states y_a and
        y_b at the interval's start and end, its control u and its length h (s).
    """
    ya, yb = ca.SX.sym('ya', N_STATES), ca.SX.sym('yb', N_STATES)
    uu, hh = ca.SX.sym('u', N_CONTROLS), ca.SX.sym('h')
    ydot = [(yb[k] - ya[k]) / hh for k in range(N_STATES)]
    if scheme == 'midpoint':
        mid = [(ya[k] + yb[k]) / 2 for k in range(N_STATES)]
    else:
        mid = [yb[k] for k in range(N_STATES)]
    res = implicit(vehicle, ydot, mid, [uu[k] for k in range(N_CONTROLS)])
    return ca.Function(
        'interval',
        [ya, yb, uu, hh, p],
        [ca.vertcat(*[res[k] / RES_SCALE[k] for k in range(N_STATES)])],
    )


def collocation_constraints(interval, states, controls, steps, p):
    """
    The collocation rows of every interval, interval after interval.

    Parameters
    ----------
    interval : casadi.Function
        From `interval_function`.
    states : SX
        States at the nodes, (N_STATES, N + 1), physical units.
    controls : SX
        Controls of the intervals, (N_CONTROLS, N).
    steps : sequence of SX
        The N interval lengths h_i (s), T times the fractions of `mesh.interval_fractions`.
    p : SX
        The NLP parameters.

    Returns
    -------
    SX
        The N_STATES * N scaled residuals.
    """
    n = controls.shape[1]
    return ca.vertcat(
        *[interval(states[:, i], states[:, i + 1], controls[:, i], steps[i], p) for i in range(n)]
    )
