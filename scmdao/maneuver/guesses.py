"""
Starting points of the maneuver NLP: a cold start from two trims, a warm one from a solution.

A cold start holds a level trim at both ends and a steady turn trim in between, along a circle
of the turn's radius; a warm start is a previous solution with its speeds and positions scaled
to the new design speed.
"""

import numpy as np

from scmdao.dynamics.states import N_STATES, STATE_INDEX
from scmdao.maneuver.end_trims import trim_controls, trim_states

#: The states scaled with the design speed by `predicted_start` (positions and velocities).
SPEED_SCALED_STATES = ('x', 'y', 'u', 'v', 'w')


def cold_start(layout, nodes, level_trim, turn_trim, speed, heading_change, time_guess=None):
    """
    A cold start: level trim at both ends, a steady turn trim in between.

    Parameters
    ----------
    layout : DecisionLayout
        The layout of the decision vector.
    nodes : ndarray
        The grid nodes as fractions of the final time.
    level_trim : array_like
        The 15 unknowns of a level trim at the design speed.
    turn_trim : array_like
        The 15 unknowns of a level turn (to port) at the design speed.
    speed : float
        V (m/s).
    heading_change : float
        chi (rad).
    time_guess : float or None
        T (s); default chi over the turn rate of ``turn_trim`` plus 1 s.

    Returns
    -------
    ndarray
        The scaled NLP start vector (not clipped to the bounds).
    """
    n = layout.intervals
    level, turn = trim_states(level_trim), trim_states(turn_trim)
    if time_guess is None:
        # the turn trim's yaw rate in body axes is R^T (0, 0, Omega)
        omega = float(np.hypot(turn['q'], turn['r']) or 0.1)
        time_guess = heading_change / omega + 1.0
    yaw = heading_change * nodes
    radius = speed * time_guess / heading_change
    y = np.zeros((N_STATES, n + 1))
    y[STATE_INDEX['x']] = radius * np.sin(yaw)
    y[STATE_INDEX['y']] = radius * (1.0 - np.cos(yaw))
    for k in turn:
        y[STATE_INDEX[k]] = turn[k]
        y[STATE_INDEX[k], 0] = y[STATE_INDEX[k], n] = level[k]
    y[STATE_INDEX['yaw']] = yaw
    u = np.tile(trim_controls(turn_trim)[:, None], (1, n))
    u_level = trim_controls(level_trim)
    return layout.pack(y, u, u_level, u_level, time_guess)


def predicted_start(layout, result, speed_ratio):
    """
    A warm-start point from a solution at another design speed.

    The trajectory is kept and its speeds and positions are scaled by the ratio of the design
    speeds (the first-order effect of a speed change on a turn at that speed).

    Parameters
    ----------
    layout : DecisionLayout
        The layout of the decision vector.
    result : ManeuverResult
        The previous solution.
    speed_ratio : float
        New design speed over the solution's.

    Returns
    -------
    ndarray
        The scaled NLP start vector.
    """
    x = result.vector.copy()
    if speed_ratio != 1.0:
        y = layout.scaled_states(x)
        y[[STATE_INDEX[s] for s in SPEED_SCALED_STATES], :] *= speed_ratio
        x[layout.states] = y.ravel(order='F')
    return x
