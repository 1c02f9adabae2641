"""
The maneuver NLP's constraints as blocks of small functions (`scmdao.core.block_nlp`).

The rows of g are, in order: one collocation residual per interval, the path constraints at each
path point, the start and the end trim, and the final heading. Each family is one small function
of a few local variables, a linear function of the scaled decision vector (scales included):

- collocation: ``(y_a, y_b, u, T)`` of interval i, with the interval's fraction h_i / T as data;
- path: the state at the point (a node, or the mean of an interval's two nodes), with the row
  references and the S25 planing-depth ratio as data, so that the compiled code does not depend
  on the limits;
- end trims: ``(y, u_trim)`` of the end node, with a flag (0 at the start, 1 at the end) that
  sets the trim's heading to 0 or chi;
- final heading: ``yaw(T)``.

These are the same expressions as the whole-graph transcription (`collocation`, `path_grid`,
`end_trims`), written on a single copy; tests/maneuver/test_blocks.py checks g, its Jacobian and
the Lagrangian Hessian against that graph.
"""

import casadi as ca
import numpy as np
import scipy.sparse as sp

from scmdao.core.block_nlp import Block
from scmdao.dynamics.states import N_CONTROLS, N_STATES, STATE_INDEX
from scmdao.maneuver.collocation import interval_function
from scmdao.maneuver.end_trims import trim_rows
from scmdao.maneuver.path import path_values
from scmdao.maneuver.scaling import TIME_SCALE, U_SCALE, Y_SCALE


class _SymbolicLimits:
    """The limits the path expressions read, as symbols (only the S25 ratio is read there)."""

    def __init__(self, planing_depth_ratio):
        self.planing_depth_ratio = planing_depth_ratio


def _arguments(copies, n_x):
    """A builder of the argument matrix: ``add(copy, local, x index, coefficient)``."""
    rows, cols, vals = [], [], []

    def add(row, col, coef):
        rows.append(row)
        cols.append(col)
        vals.append(coef)

    def matrix(n_v):
        return sp.csr_matrix((vals, (rows, cols)), shape=(copies * n_v, n_x))

    return add, matrix


def collocation_block(vehicle, p, layout, nodes, rows, scheme='midpoint', interval=None):
    """The collocation rows: one copy per interval (see the module docstring).

    ``interval`` is `interval_function`'s result for the vehicle, p and scheme, if the caller
    has it already.
    """
    n = layout.intervals
    if interval is None:
        interval = interval_function(vehicle, p, scheme)
    v = ca.SX.sym('v', 2 * N_STATES + N_CONTROLS + 1)
    d = ca.SX.sym('d', 1)
    ya, yb = v[:N_STATES], v[N_STATES : 2 * N_STATES]
    u, tf = v[2 * N_STATES : 2 * N_STATES + N_CONTROLS], v[-1]
    f = ca.Function('collocation', [v, p, d], [interval(ya, yb, u, tf * d, p)])
    add, matrix = _arguments(n, layout.size)
    n_v = v.shape[0]
    for i in range(n):
        for k in range(N_STATES):
            add(i * n_v + k, layout.states.start + N_STATES * i + k, Y_SCALE[k])
            add(i * n_v + N_STATES + k, layout.states.start + N_STATES * (i + 1) + k, Y_SCALE[k])
        for k in range(N_CONTROLS):
            add(i * n_v + 2 * N_STATES + k, layout.controls.start + N_CONTROLS * i + k, U_SCALE[k])
        add(i * n_v + n_v - 1, layout.time, TIME_SCALE)
    return Block(f, matrix(n_v), np.diff(nodes)[None, :], rows)


def path_block(vehicle, p, speed, layout, constraints, limits, at_nodes, rows):
    """The path rows: one copy per path point, in `path_grid.path_points` order."""
    n = layout.intervals
    y = ca.SX.sym('y', N_STATES)
    n_c = len(constraints)
    d = ca.SX.sym('d', n_c + 1)
    values, _ = path_values(
        vehicle, [y[k] for k in range(N_STATES)], speed, _SymbolicLimits(d[n_c])
    )
    f = ca.Function('path', [y, p, d], [ca.vertcat(*values) / d[:n_c]])
    # each point as the node weights it averages: (node, weight) pairs
    points = [[(0, 1.0)]]
    for i in range(n):
        points.append([(i, 0.5), (i + 1, 0.5)])
        if at_nodes and i < n - 1:
            points.append([(i + 1, 1.0)])
    points.append([(n, 1.0)])
    add, matrix = _arguments(len(points), layout.size)
    for j, pt in enumerate(points):
        for node, w in pt:
            for k in range(N_STATES):
                add(j * N_STATES + k, layout.states.start + N_STATES * node + k, w * Y_SCALE[k])
    data = np.concatenate([[c.ref for c in constraints], [limits.planing_depth_ratio]])
    return Block(f, matrix(N_STATES), np.tile(data[:, None], (1, len(points))), rows)


def end_trim_block(vehicle, p, speed, layout, rows):
    """The start and the end trim rows: two copies, heading 0 then chi (the last parameter)."""
    n = layout.intervals
    v = ca.SX.sym('v', N_STATES + N_CONTROLS)
    d = ca.SX.sym('d', 1)
    chi = p[p.shape[0] - 1]
    f = ca.Function(
        'end_trim', [v, p, d], [trim_rows(vehicle, speed, v[:N_STATES], v[N_STATES:], d * chi)]
    )
    add, matrix = _arguments(2, layout.size)
    n_v = N_STATES + N_CONTROLS
    for j, (node, controls) in enumerate(((0, layout.start_controls), (n, layout.end_controls))):
        for k in range(N_STATES):
            add(j * n_v + k, layout.states.start + N_STATES * node + k, Y_SCALE[k])
        for k in range(N_CONTROLS):
            add(j * n_v + N_STATES + k, controls.start + k, U_SCALE[k])
    return Block(f, matrix(n_v), np.array([[0.0, 1.0]]), rows)


def final_heading_block(p, layout, rows):
    """The final-heading row yaw(T) - chi."""
    v, d = ca.SX.sym('v', 1), ca.SX.sym('d', 1)
    f = ca.Function('final_heading', [v, p, d], [v - p[p.shape[0] - 1]])
    k = STATE_INDEX['yaw']
    add, matrix = _arguments(1, layout.size)
    add(0, layout.states.start + N_STATES * layout.intervals + k, Y_SCALE[k])
    return Block(f, matrix(1), np.zeros((1, 1)), rows)
