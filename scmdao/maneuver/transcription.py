"""
Direct transcription of the minimum-time heading change (SPEC equations S16, S17).

Time is mapped to s = t / T on a grid of N intervals graded towards both ends (`mesh`); states
y_0..y_N at the nodes,
piecewise-constant controls u_0..u_{N-1}, and the free final time T are the unknowns, with the
implicit midpoint rule f((y_{i+1} - y_i) / h_i, (y_i + y_{i+1}) / 2, u_i) = 0 on interval i.
The maneuver starts in a level trim at the design speed V with heading 0 and ends in a level
trim at V with heading chi: both are imposed as the trim residuals of SPEC 6 with their own
trim controls (``u_start``, ``u_end``), so they are exact trims of the same model. Path
constraints at every node: each fin pierces the cavity wall, the cavity clears the afterbody,
the planing depth stays within 0.3 R_veh, and the nose stays within a depth band.

The design (the 8 design variables and 3 fixed parameters) and chi are NLP parameters p, and
every p-dependent limit is a constraint g(x, p), never a bound: the envelope theorem then gives
dT*/dp = -lam_p from the same solve (CasADi's ``calc_lam_p``).

`ManeuverNLP` composes the pieces, each in its own module: the layout and scaling of the
decision vector (`scaling`), the objective (`objective`), the collocation rows (`collocation`),
the path rows at the path points (`path_grid`, on the table of `path`), the end trims and end
states (`end_trims`), the bounds (`bounds`), the way IPOPT's derivatives are evaluated
(`derivatives`), IPOPT's options (`solver_options`), the starting points (`guesses`), the result
of a solve (`result`) and the report of the binding limits (`activity`).
"""

import time

import casadi as ca
import numpy as np

from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.core.threads import after_ipopt_loaded
from scmdao.dynamics.states import CONTROL_NAMES, STATE_NAMES
from scmdao.dynamics.vehicle import DEFAULT_OPTIONS, Vehicle
from scmdao.geometry.design import DESIGN_VARIABLES, FIXED_PARAMETERS
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.maneuver.activity import limit_activity
from scmdao.maneuver.blocks import (
    collocation_block,
    end_trim_block,
    final_heading_block,
    path_block,
)
from scmdao.maneuver.bounds import decision_bounds
from scmdao.maneuver.collocation import collocation_constraints, interval_function
from scmdao.maneuver.derivatives import block_nlp, derivatives_mode
from scmdao.maneuver.end_trims import END_TRIM_RESIDUALS, final_heading_row, trim_rows
from scmdao.maneuver.guesses import cold_start, predicted_start
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.mesh import GRID_CLUSTERING, node_fractions
from scmdao.maneuver.objective import CONTROL_SMOOTHING, control_variation
from scmdao.maneuver.path import margins, path_constraints, violation
from scmdao.maneuver.path_grid import path_bounds, path_function, path_points, path_rows, path_times
from scmdao.maneuver.result import ManeuverError, ManeuverResult
from scmdao.maneuver.scaling import TIME_SCALE, TRIM_RESIDUAL_SCALE, DecisionLayout
from scmdao.maneuver.solver_options import solver_options

#: What this module gives: the NLP, and with it `ManeuverError` and `ManeuverResult` (defined in
#: `scmdao.maneuver.result`), what its solves give.
__all__ = ['PARAMETER_NAMES', 'ManeuverError', 'ManeuverNLP', 'ManeuverResult']

#: Parameters of the maneuver NLP, in order.
PARAMETER_NAMES = (*DESIGN_VARIABLES, *FIXED_PARAMETERS, 'heading_change')


def _stack(blocks):
    """Stack named row blocks into one column; return it and each block's rows."""
    rows, start = {}, 0
    for name, block in blocks.items():
        rows[name] = slice(start, start + block.shape[0])
        start += block.shape[0]
    return ca.vertcat(*blocks.values()), rows


class ManeuverNLP:
    """
    The transcribed NLP, built once per (intervals, environment, options, limits).

    Parameters
    ----------
    intervals : int
        Number N of grid intervals.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ManeuverLimits
        Control and path limits.
    max_iter : int
        IPOPT iteration limit.
    max_wall_time : float or None
        IPOPT wall-time limit per solve (s); None (default): none.
    control_smoothing : float
        Weight of the control-variation penalty in the objective.
    scheme : str
        Collocation scheme (`collocation.interval_function`).
    ipopt_options : dict or None
        Further IPOPT options.
    path_at_nodes : bool
        Impose the path constraints at the interior nodes too, not only at the midpoints
        (`path_grid.path_points`).
    clustering : float
        Grading of the time grid towards its ends (`mesh.GRID_CLUSTERING`; 0: uniform).
    derivatives : str
        How IPOPT's constraint Jacobian and Lagrangian Hessian are evaluated: ``'compiled'``
        (the default: assembled from the derivatives of the small functions of `blocks`,
        compiled to C once and cached on disk, `scmdao.core.compile`), ``'mapped'`` (the same
        blocks on CasADi's virtual machine; what ``'compiled'`` falls back to without a C
        compiler) or ``'expanded'`` (one SX graph of the whole NLP differentiated as a whole).
        ``'auto'`` reads ``$SCMDAO_MANEUVER_DERIVATIVES``, default ``'compiled'``.

    Attributes
    ----------
    intervals : int
        N.
    nodes : ndarray
        The N + 1 grid nodes as fractions of the final time (`mesh.node_fractions`).
    env, opts, limits
        As given.
    layout : DecisionLayout
        The layout and scaling of the decision vector x.
    rows : dict
        The rows of each constraint block in g: ``collocation``, ``path``, ``start_trim``,
        ``end_trim``, ``final_heading``.
    path : tuple of PathConstraint
        The path-constraint table.
    n_variables, n_constraints : int
        Sizes of x and g.
    build_time : float
        Time to build the two IPOPT solvers (s).
    derivatives : str
        The derivatives in use: ``'compiled'``, ``'mapped'`` or ``'expanded'``.
    """

    def __init__(
        self,
        intervals=DEFAULT_INTERVALS,
        env=DEFAULT_ENVIRONMENT,
        opts=DEFAULT_OPTIONS,
        limits=DEFAULT_MANEUVER_LIMITS,
        max_iter=500,
        max_wall_time=None,
        control_smoothing=CONTROL_SMOOTHING,
        scheme='midpoint',
        ipopt_options=None,
        path_at_nodes=True,
        clustering=GRID_CLUSTERING,
        derivatives='auto',
    ):
        if not isinstance(intervals, int) or intervals < 4:
            raise ValueError(f'intervals = {intervals!r} must be an integer >= 4')
        self.intervals, self.env, self.opts, self.limits = intervals, env, opts, limits
        self.path_at_nodes = bool(path_at_nodes)
        self.nodes = node_fractions(intervals, clustering)
        self.layout = layout = DecisionLayout(intervals)
        x = ca.SX.sym('x', layout.size)
        p = ca.SX.sym('p', len(PARAMETER_NAMES))
        veh = Vehicle({k: p[i] for i, k in enumerate(PARAMETER_NAMES[:-1])}, env=env, opts=opts)
        speed, chi = p[PARAMETER_NAMES.index('speed')], p[PARAMETER_NAMES.index('heading_change')]
        interval = interval_function(veh, p, scheme)
        self.path = path_constraints(limits)
        self._f_path = path_function(veh, p, speed, limits)

        d = layout.unpack(x)
        blocks = {
            'collocation': collocation_constraints(
                interval, d.states, d.controls, [d.time * w for w in np.diff(self.nodes)], p
            )
        }
        points = path_points(d.states, self.path_at_nodes)
        self._n_points = len(points)
        blocks['path'] = path_rows(self._f_path, points, p, self.path)
        blocks['start_trim'] = trim_rows(veh, speed, d.states[:, 0], d.start_controls, 0.0)
        blocks['end_trim'] = trim_rows(veh, speed, d.states[:, intervals], d.end_controls, chi)
        blocks['final_heading'] = final_heading_row(d.states, chi)
        g, self.rows = _stack(blocks)
        self._g_path = self.rows['path']
        self._g_trim = slice(self.rows['start_trim'].start, self.rows['end_trim'].stop)
        self._lbg, self._ubg = np.zeros(g.shape[0]), np.zeros(g.shape[0])
        self._lbg[self._g_path], self._ubg[self._g_path] = path_bounds(self.path, self._n_points)
        self._lbx, self._ubx = decision_bounds(layout, limits)

        rough = control_variation(d.controls)
        self._f_rough = ca.Function('roughness', [x], [rough])
        f_obj = x[layout.time] + control_smoothing * rough
        self.n_variables, self.n_constraints = int(x.shape[0]), int(g.shape[0])
        nlp = {'x': x, 'p': p, 'f': f_obj, 'g': g}
        cold, warm = solver_options(max_iter, max_wall_time, ipopt_options)
        t0 = time.perf_counter()
        self.derivatives = derivatives_mode(derivatives)
        if self.derivatives != 'expanded':
            blocks = self._blocks(veh, p, speed, scheme, interval)
            nlp, own, self._grad_p_lagrangian, self.derivatives = block_nlp(
                x, p, f_obj, g.shape[0], blocks, compile=self.derivatives == 'compiled'
            )
            cold, warm = dict(cold, **own), dict(warm, **own)
        self._nlp, self._warm_options = nlp, warm
        self._cold = ca.nlpsol('maneuver', 'ipopt', nlp, cold)
        after_ipopt_loaded()
        self._warm_solver = None
        self.build_time = time.perf_counter() - t0
        self._f_trim_res = ca.Function('trim_res', [x, p], [g[self._g_trim]])

    def _blocks(self, veh, p, speed, scheme, interval):
        """The constraint blocks of g, in row order (`blocks`)."""
        r = self.rows
        return [
            collocation_block(
                veh, p, self.layout, self.nodes, r['collocation'], scheme, interval=interval
            ),
            path_block(
                veh, p, speed, self.layout, self.path, self.limits, self.path_at_nodes, r['path']
            ),
            end_trim_block(
                veh, p, speed, self.layout, slice(r['start_trim'].start, r['end_trim'].stop)
            ),
            final_heading_block(p, self.layout, r['final_heading']),
        ]

    @property
    def _warm(self):
        """The warm-start solver, built on first use (most structures are only solved cold)."""
        if self._warm_solver is None:
            self._warm_solver = ca.nlpsol('maneuver_warm', 'ipopt', self._nlp, self._warm_options)
        return self._warm_solver

    # ------------------------------------------------------------------------------------------
    def path_times(self, final_time):
        """Times (s) of the path-constraint points."""
        return path_times(self.nodes, final_time, self.path_at_nodes)

    def parameters(self, design, heading_change):
        """NLP parameter vector from a design mapping and the heading change (rad)."""
        return np.array([float(design[k]) for k in PARAMETER_NAMES[:-1]] + [heading_change])

    def initial_guess(self, level_trim, turn_trim, speed, heading_change, time_guess=None):
        """
        A cold start within the bounds (`guesses.cold_start`, whose parameters it takes).

        Returns
        -------
        ndarray
            The scaled NLP start vector.
        """
        x = cold_start(
            self.layout, self.nodes, level_trim, turn_trim, speed, heading_change, time_guess
        )
        return np.clip(x, self._lbx, self._ubx)

    def predict(self, result, p):
        """
        A warm-start point for parameters p from a solution at others (`guesses.predicted_start`).

        Parameters
        ----------
        result : ManeuverResult
            The previous solution.
        p : ndarray
            The new NLP parameters.

        Returns
        -------
        ndarray
            The scaled NLP start vector.
        """
        if result.parameters is None:
            return result.vector.copy()
        k = PARAMETER_NAMES.index('speed')
        return predicted_start(self.layout, result, float(p[k] / result.parameters[k]))

    def solve(self, p, x0, warm=None, fixed_time=None):
        """
        Solve the NLP for parameters p.

        Parameters
        ----------
        p : ndarray
            NLP parameters (see `parameters`).
        x0 : ndarray
            Scaled start vector.
        warm : tuple or None
            ``(lam_x, lam_g)`` of a previous solution for a primal-dual warm start.
        fixed_time : float or None
            Fix T instead of minimizing it (s).

        Returns
        -------
        ManeuverResult
            The result (``success`` False on failure; never raises for a failed solve).
        """
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        if fixed_time is not None:
            lbx[self.layout.time] = ubx[self.layout.time] = fixed_time / TIME_SCALE
        args = {
            'x0': np.clip(x0, lbx, ubx),
            'p': p,
            'lbx': lbx,
            'ubx': ubx,
            'lbg': self._lbg,
            'ubg': self._ubg,
        }
        solver = self._cold
        if warm is not None:
            solver = self._warm
            args['lam_x0'], args['lam_g0'] = warm
        t0 = time.perf_counter()
        sol = solver(**args)
        wall = time.perf_counter() - t0
        st = solver.stats()
        return self._result(sol, st, p, wall)

    def limit_activity(self, result):
        """
        Each documented limit, the extreme value reached, and the multiplier where it binds.

        Parameters
        ----------
        result : ManeuverResult
            A solution of this NLP.

        Returns
        -------
        dict
            Limit name (a field of `ManeuverLimits` or `ControlLimits`, or a path constraint)
            -> ``{'limit': documented value, 'extreme': value nearest to it, 'units': ...,
            'multiplier': largest |multiplier| of the rows of that limit}``. The values are
            physical (SI); a limit binds where ``extreme`` equals ``limit`` and the multiplier is
            not zero.
        """
        return limit_activity(self.layout, self.limits, self.path, self._g_path, result)

    def _result(self, sol, st, p, wall):
        n = self.intervals
        x = np.asarray(sol['x']).ravel()
        d = self.layout.unpack(x)
        y, tf = d.states, float(d.time)
        points = path_points(y, self.path_at_nodes)
        path = np.zeros((len(self.path), self._n_points))
        depth = np.zeros(self._n_points)
        for i, pt in enumerate(points):
            pv, dv = self._f_path(pt, p)
            path[:, i] = np.asarray(pv).ravel()
            depth[i] = float(dv)
        node_path = np.column_stack(
            [np.asarray(self._f_path(y[:, i], p)[0]).ravel() for i in range(n + 1)]
        )
        trim_scale = np.array([TRIM_RESIDUAL_SCALE[k] for k in END_TRIM_RESIDUALS])
        tr = np.asarray(self._f_trim_res(x, p)).ravel() * np.tile(trim_scale, 2)
        n_trim = len(END_TRIM_RESIDUALS)

        if self.derivatives == 'expanded':
            lam_p = np.asarray(sol['lam_p']).ravel() * TIME_SCALE
        else:
            lam_g = np.asarray(sol['lam_g']).ravel()
            lam_p = -np.asarray(self._grad_p_lagrangian(x, p, lam_g)).ravel() * TIME_SCALE
        status = st['return_status']
        ok = status in ('Solve_Succeeded', 'Solved_To_Acceptable_Level')
        result = ManeuverResult(
            success=bool(ok),
            status=status,
            time=tf,
            objective=float(sol['f']) * TIME_SCALE,
            iterations=int(st['iter_count']),
            solve_time=wall,
            t=tf * self.nodes,
            states={k: y[i] for i, k in enumerate(STATE_NAMES)},
            controls={k: d.controls[i] for i, k in enumerate(CONTROL_NAMES)},
            start_controls=dict(zip(CONTROL_NAMES, d.start_controls)),
            end_controls=dict(zip(CONTROL_NAMES, d.end_controls)),
            margins={**margins(self.path, path), 'planing_depth': depth},
            trim_residual_norm=(
                float(np.linalg.norm(tr[:n_trim])),
                float(np.linalg.norm(tr[n_trim:])),
            ),
            sensitivity={k: float(-lam_p[i]) for i, k in enumerate(PARAMETER_NAMES)},
            path_t=self.path_times(tf),
            parameters=np.asarray(p, dtype=float).copy(),
            margins_by_row=path,
            path_violation=violation(self.path, path),
            node_violation=violation(self.path, node_path),
            node_margins=margins(self.path, node_path),
            vector=x,
            multipliers=(np.asarray(sol['lam_x']).ravel(), np.asarray(sol['lam_g']).ravel()),
        )
        result.limits = self.limit_activity(result)
        return result
