"""
Where on the grid the maneuver's path constraints hold, and their NLP rows.

The constraints themselves, their units, references and bounds are the table of
`scmdao.maneuver.path`. They hold at the two end nodes and at every interval midpoint, and by
default at the interior nodes as well: on a stiff mode (roll, with the fins' damping) the
midpoint rule determines the interval averages well while the node values ring, so the
midpoints carry the physical checks. Each row is value / ref, and so are its bounds.
"""

import casadi as ca
import numpy as np

from scmdao.dynamics.states import N_STATES
from scmdao.maneuver.path import path_values


def path_function(vehicle, p, speed, limits):
    """
    The path-constraint values at one state as a CasADi function.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (on the NLP parameters ``p``).
    p : SX
        The NLP parameters.
    speed : SX
        Design speed V (m/s).
    limits : ManeuverLimits
        The limits.

    Returns
    -------
    casadi.Function
        ``path(y, p)`` -> (the physical values in `path_constraints` order, the planing depth).
    """
    y = ca.SX.sym('y', N_STATES)
    values, depth = path_values(vehicle, [y[k] for k in range(N_STATES)], speed, limits)
    return ca.Function('path', [y, p], [ca.vertcat(*values), depth])


def path_points(states, at_nodes=True):
    """
    The states at the path points, in time order.

    Parameters
    ----------
    states : ndarray or SX
        States at the nodes, (N_STATES, N + 1).
    at_nodes : bool
        Include the interior nodes (else only the two end nodes and the midpoints).

    Returns
    -------
    list
        The state columns: the first node, then each interval's midpoint (followed by the
        interval's end node when ``at_nodes``), then the last node.
    """
    n = states.shape[1] - 1
    mids = [(states[:, i] + states[:, i + 1]) / 2 for i in range(n)]
    if not at_nodes:
        return [states[:, 0]] + mids + [states[:, n]]
    points = [states[:, 0]]
    for i in range(n):
        points += [mids[i], states[:, i + 1]]
    return points


def path_times(nodes, final_time, at_nodes=True):
    """
    Times (s) of the path points of `path_points`.

    Parameters
    ----------
    nodes : ndarray
        The N + 1 grid nodes as fractions of the final time (`mesh.node_fractions`).
    final_time : float
        T (s).
    at_nodes : bool
        As in `path_points`.

    Returns
    -------
    ndarray
        2 N + 1 times (N + 2 without the interior nodes).
    """
    s = np.asarray(nodes, dtype=float)
    mids = (s[:-1] + s[1:]) / 2
    if not at_nodes:
        return np.concatenate([[0.0], mids, [1.0]]) * final_time
    out = np.empty(2 * (s.size - 1) + 1)
    out[0::2], out[1::2] = s, mids
    return out * final_time


def path_rows(function, points, p, constraints):
    """
    The scaled path rows at every point, point after point.

    Parameters
    ----------
    function : casadi.Function
        From `path_function`.
    points : list of SX
        From `path_points`.
    p : SX
        The NLP parameters.
    constraints : sequence of PathConstraint
        The table (for the references).

    Returns
    -------
    SX
        len(constraints) * len(points) rows, each value / ref.
    """
    ref = np.array([c.ref for c in constraints])
    return ca.vertcat(*[function(pt, p)[0] / ref for pt in points])


def path_bounds(constraints, n_points):
    """
    The scaled bounds of the rows of `path_rows`.

    Parameters
    ----------
    constraints : sequence of PathConstraint
        The table.
    n_points : int
        Number of path points.

    Returns
    -------
    tuple of ndarray
        ``(lower, upper)``, each len(constraints) * n_points, the physical bounds over ref.
    """
    ref = np.array([c.ref for c in constraints])
    lower = np.array([c.lower for c in constraints]) / ref
    upper = np.array([c.upper for c in constraints]) / ref
    return np.tile(lower, n_points), np.tile(upper, n_points)
