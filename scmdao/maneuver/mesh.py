"""
The time grid of the transcription: N intervals graded towards both ends of the maneuver.

The turn opens and closes with short transients: the controls saturate while the vehicle rolls
in, and again while it rolls out and settles into the final level trim; in between, the path
limits (memory rotation, speed band, incidence) hold along a smooth constrained arc. With
piecewise-constant controls the transients are resolved only to within an interval, so on a
uniform grid the minimum time converges at first order: doubling N = 40 moves the nominal time
by 1.3 %. A grid graded towards the ends, the a-priori refinement where the solution changes
fastest (J. T. Betts, *Practical Methods for Optimal Control Using Nonlinear Programming*,
2nd ed., SIAM 2010, section 4.7), puts short intervals into the transients and long ones on the
smooth arc. The nodes are the image of a uniform grid xi_i = i / N under the smooth map

    s(xi) = xi - a sin(2 pi xi) / (2 pi),     ds/dxi = 1 - a cos(2 pi xi),

so that the end intervals are (1 - a) / N and the middle ones (1 + a) / N of the final time.
Doubling N halves every interval of the same map, so the doubling check measures the
discretization error alone. ``a = 0.6`` (`GRID_CLUSTERING`) was chosen from the nominal vehicle's
grid convergence (docs/solver_notes.md 12.6): the 40 -> 80 doubling moves its time by -0.55 %,
against -1.32 % on the uniform grid (a = 0) and -0.26 % at a = 0.8, which costs twice the IPOPT
iterations.
"""

import numpy as np

#: Grading a of the time grid towards the ends (0: uniform; must be below 1).
GRID_CLUSTERING = 0.6


def node_fractions(intervals, clustering=GRID_CLUSTERING):
    """
    The grid nodes as fractions s = t / T of the final time.

    Parameters
    ----------
    intervals : int
        N.
    clustering : float
        Grading a, 0 <= a < 1 (0: uniform).

    Returns
    -------
    ndarray
        The N + 1 nodes, from 0 to 1, increasing.
    """
    if not 0.0 <= clustering < 1.0:
        raise ValueError(f'grid clustering = {clustering!r} must be in [0, 1)')
    xi = np.arange(intervals + 1) / intervals
    s = xi - clustering * np.sin(2.0 * np.pi * xi) / (2.0 * np.pi)
    s[0], s[-1] = 0.0, 1.0
    return s


def interval_fractions(intervals, clustering=GRID_CLUSTERING):
    """
    The interval lengths as fractions of the final time (they sum to 1).

    Parameters
    ----------
    intervals : int
        N.
    clustering : float
        Grading a, as in `node_fractions`.

    Returns
    -------
    ndarray
        The N interval fractions.
    """
    return np.diff(node_fractions(intervals, clustering))
