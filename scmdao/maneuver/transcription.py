"""
Direct transcription of the minimum-time heading change (SPEC equations S16, S17).

Time is mapped to s = t / T on a uniform grid of N intervals; states y_0..y_N at the nodes,
piecewise-constant controls u_0..u_{N-1}, and the free final time T are the unknowns, with the
implicit midpoint rule f((y_{i+1} - y_i) / h, (y_i + y_{i+1}) / 2, u_i) = 0 on each interval.
The maneuver starts in a level trim at the design speed V with heading 0 and ends in a level
trim at V with heading chi: both are imposed as the trim residuals of SPEC 6 with their own
trim controls (``u_start``, ``u_end``), so they are exact trims of the same model. Path
constraints at every node: each fin pierces the cavity wall, the cavity clears the afterbody,
the planing depth stays within 0.3 R_veh, and the nose stays within a depth band.

The design (the 8 design variables and 3 fixed parameters) and chi are NLP parameters p, and
every p-dependent limit is a constraint g(x, p), never a bound: the envelope theorem then gives
dT*/dp = -lam_p from the same solve (CasADi's ``calc_lam_p``).
"""

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.dynamics.eom import implicit
from scmdao.dynamics.states import CONTROL_NAMES, N_CONTROLS, N_STATES, STATE_INDEX, STATE_NAMES
from scmdao.dynamics.vehicle import DEFAULT_OPTIONS, Vehicle
from scmdao.geometry.design import DESIGN_VARIABLES, FIXED_PARAMETERS
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.path import margins, path_constraints, path_values, violation
from scmdao.trim.residuals import trim_residuals

#: Parameters of the maneuver NLP, in order.
PARAMETER_NAMES = (*DESIGN_VARIABLES, *FIXED_PARAMETERS, 'heading_change')

_Y_SCALE = np.array([100, 100, 1, 1, 1, 1, 100, 10, 10, 1, 1, 1], dtype=float)
_U_SCALE = np.array([1e4, 0.1, 0.1, 0.1, 0.1, 0.1])
_T_SCALE = 10.0
_RES_SCALE = np.array([100, 100, 100, 1, 1, 1, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3], dtype=float)
_TRIM_SCALE = np.array([1e3] * 6 + [10.0] * 3 + [0.1] * 3 + [10.0])


#: IPOPT iteration limit of a cold start: on the 40 seeded designs of
#: benchmarks/bench_cold_solves.py every converged start needed fewer, except one start of one
#: design (389) whose answer another start matched to 1 %; a start that wanders longer is
#: abandoned for the next one (docs/model.md 12.4).
COLD_START_MAX_ITER = 300

#: Weight of the control-variation penalty added to T / (10 s) in the NLP objective. The
#: minimum-time problem has singular arcs on which piecewise-constant controls chatter; this
#: tiny penalty picks the smoothest of the near-optimal controls. It moves T* by about 4e-6
#: relative on the nominal vehicle (docs/model.md, "Maneuver").
CONTROL_SMOOTHING = 1e-5


def _state_limits(limits):
    """Magnitude bounds of the states (symmetric): state name -> bound."""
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


class ManeuverError(RuntimeError):
    """The maneuver NLP failed; the message carries IPOPT's status and the design."""


@dataclass
class ManeuverResult:
    """
    A solved minimum-time maneuver.

    Attributes
    ----------
    success : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    status : str
        IPOPT's return status.
    time : float
        Final time T (s).
    objective : float
        The NLP objective J = T + (regularization), in s; its design derivatives are
        `sensitivity` (exact, by the envelope theorem). J - T is about 1e-5 s.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the solve (s).
    t : ndarray
        Node times (N + 1,) (s).
    states : dict
        State name -> node values (N + 1,), SI units.
    controls : dict
        Control name -> interval values (N,), SI units.
    start_controls, end_controls : dict
        Controls of the initial and final trims.
    margins : dict
        Path-constraint values at the path points (start, interval midpoints, end; times in
        ``path_t``): ``fin_immersion`` (4, N + 2) (>= 0), ``cavity_clearance`` (<= 0),
        ``planing_margin`` (<= 0), ``planing_depth`` (m).
    trim_residual_norm : tuple
        Norms of the initial and final trim residuals.
    sensitivity : dict
        dT*/dp for every NLP parameter (s per SI unit), from -lam_p.
    vector : ndarray
        The NLP solution (for warm starts).
    multipliers : tuple
        ``(lam_x, lam_g)`` of the solution (for warm starts).
    path_t : ndarray
        Times of the path-constraint points (s).
    node_margins : dict
        The same path quantities evaluated at the grid nodes (N + 1).
    parameters : ndarray
        The NLP parameters of the solve (design and heading change).
    path_violation, node_violation : float
        Worst violation (>= 0; 0 when all hold) of the path constraints at the path points
        (where they are imposed) and at the nodes, in the units of `maneuver.path`.
    iterations_total : int
        IPOPT iterations over every start tried.
    limits : dict
        Every documented limit with the extreme value reached and its multiplier
        (`ManeuverNLP.limit_activity`): which limits bind.
    margins_by_row : ndarray
        Values of the path constraints (rows in `scmdao.maneuver.path.path_constraints` order)
        at the path points, physical units.
    """

    success: bool
    status: str
    time: float
    objective: float
    iterations: int
    solve_time: float
    t: np.ndarray
    states: dict
    controls: dict
    start_controls: dict
    end_controls: dict
    margins: dict
    trim_residual_norm: tuple
    sensitivity: dict
    vector: np.ndarray = field(repr=False, default=None)
    multipliers: tuple = field(repr=False, default=None)
    path_t: np.ndarray = field(repr=False, default=None)
    node_margins: dict = field(repr=False, default=None)
    parameters: np.ndarray = field(repr=False, default=None)
    path_violation: float = 0.0
    node_violation: float = 0.0
    iterations_total: int = 0
    margins_by_row: np.ndarray = field(repr=False, default=None)
    limits: dict = field(repr=False, default=None)

    def min_margin(self):
        """Worst path-constraint margin (m; >= 0 when every path constraint holds)."""
        m = self.margins
        return float(
            min(m['fin_immersion'].min(), -m['cavity_clearance'].max(), -m['planing_margin'].max())
        )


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
    max_wall_time : float
        IPOPT wall-time limit (s).

    Attributes
    ----------
    intervals : int
        N.
    env, opts, limits
        As given.
    """

    def __init__(
        self,
        intervals=DEFAULT_INTERVALS,
        env=DEFAULT_ENVIRONMENT,
        opts=DEFAULT_OPTIONS,
        limits=DEFAULT_MANEUVER_LIMITS,
        max_iter=500,
        max_wall_time=120.0,
        control_smoothing=CONTROL_SMOOTHING,
        scheme='midpoint',
        ipopt_options=None,
        path_at_nodes=True,
    ):
        if not isinstance(intervals, int) or intervals < 4:
            raise ValueError(f'intervals = {intervals!r} must be an integer >= 4')
        self.intervals, self.env, self.opts, self.limits = intervals, env, opts, limits
        n = intervals
        self._ny = N_STATES * (n + 1)
        self._nu = N_CONTROLS * n
        nx = self._ny + self._nu + 2 * N_CONTROLS + 1
        x = ca.SX.sym('x', nx)
        p = ca.SX.sym('p', len(PARAMETER_NAMES))
        veh = Vehicle({k: p[i] for i, k in enumerate(PARAMETER_NAMES[:-1])}, env=env, opts=opts)
        speed, chi = p[PARAMETER_NAMES.index('speed')], p[-1]

        # one interval and one node as SX functions, inlined into the SX graph of the NLP
        ya, yb = ca.SX.sym('ya', N_STATES), ca.SX.sym('yb', N_STATES)
        uu, hh = ca.SX.sym('u', N_CONTROLS), ca.SX.sym('h')
        ydot = [(yb[k] - ya[k]) / hh for k in range(N_STATES)]
        if scheme == 'midpoint':
            mid = [(ya[k] + yb[k]) / 2 for k in range(N_STATES)]
        else:
            mid = [yb[k] for k in range(N_STATES)]
        res = implicit(veh, ydot, mid, [uu[k] for k in range(N_CONTROLS)])
        f_int = ca.Function(
            'interval',
            [ya, yb, uu, hh, p],
            [ca.vertcat(*[res[k] / _RES_SCALE[k] for k in range(N_STATES)])],
        )
        yn = ca.SX.sym('y', N_STATES)
        self.path = path_constraints(limits)
        self._path_ref = np.array([c.ref for c in self.path])
        path, depth = path_values(veh, [yn[k] for k in range(N_STATES)], speed, limits)
        path = ca.vertcat(*path)
        self._f_path = ca.Function('path', [yn, p], [path, depth])

        ys = ca.reshape(x[: self._ny], N_STATES, n + 1) * _Y_SCALE[:, None]
        us = ca.reshape(x[self._ny : self._ny + self._nu], N_CONTROLS, n) * _U_SCALE[:, None]
        off = self._ny + self._nu
        u_start = x[off : off + N_CONTROLS] * _U_SCALE
        u_end = x[off + N_CONTROLS : off + 2 * N_CONTROLS] * _U_SCALE
        h = x[-1] * _T_SCALE / n

        def trim_g(y, u, heading):
            # The first 12 trim residuals; the 13th (zero sideslip) is implied here, because
            # the roll is fixed at zero and the velocity residual then gives v = 0 already:
            # keeping both rows would make the constraint Jacobian rank-deficient.
            z = [y[k] for k in range(3, 12)] + [u[k] for k in range(6)]
            r = trim_residuals(veh, speed, 0.0, z, heading=heading)
            return ca.vertcat(*[r[k] / _TRIM_SCALE[k] for k in range(12)])

        g = [f_int(ys[:, i], ys[:, i + 1], us[:, i], h, p) for i in range(n)]
        # Path constraints at the two end nodes and at every interval midpoint: on a stiff mode
        # (roll, with the fins' damping) the midpoint rule determines the interval averages well
        # while the node values ring, so the physical checks use the averages.
        self.path_at_nodes = bool(path_at_nodes)
        points = self._path_points(ys, n)
        self._n_points = len(points)
        # each path row is value / ref, and so are its bounds (maneuver/path.py)
        g += [self._f_path(pt, p)[0] / self._path_ref for pt in points]
        g += [trim_g(ys[:, 0], u_start, 0.0), trim_g(ys[:, n], u_end, chi), ys[5, n] - chi]
        g = ca.vertcat(*g)
        n_path = len(self.path)
        self._g_path = slice(N_STATES * n, N_STATES * n + n_path * self._n_points)
        self._g_trim = slice(self._g_path.stop, self._g_path.stop + 24)
        self._lbg = np.zeros(g.shape[0])
        self._ubg = np.zeros(g.shape[0])
        lower = np.array([c.lower for c in self.path]) / self._path_ref
        upper = np.array([c.upper for c in self.path]) / self._path_ref
        self._lbg[self._g_path] = np.tile(lower, self._n_points)
        self._ubg[self._g_path] = np.tile(upper, self._n_points)

        lo_u, hi_u = limits.controls.bounds()
        yhi = np.full(N_STATES, np.inf)
        for name, value in _state_limits(limits).items():
            yhi[STATE_INDEX[name]] = value
        ylo = -yhi
        ylo[STATE_INDEX['u']] = 1.0
        ylo, yhi = np.tile(ylo[:, None], (1, n + 1)), np.tile(yhi[:, None], (1, n + 1))
        # start at the origin with zero roll and heading; end wings level
        for k in ('x', 'y', 'z', 'roll', 'yaw'):
            ylo[STATE_INDEX[k], 0] = yhi[STATE_INDEX[k], 0] = 0.0
        ylo[STATE_INDEX['roll'], n] = yhi[STATE_INDEX['roll'], n] = 0.0
        lbx = np.concatenate(
            [
                (ylo / _Y_SCALE[:, None]).ravel(order='F'),
                np.tile(lo_u / _U_SCALE, n + 2),
                [limits.min_time / _T_SCALE],
            ]
        )
        ubx = np.concatenate(
            [
                (yhi / _Y_SCALE[:, None]).ravel(order='F'),
                np.tile(hi_u / _U_SCALE, n + 2),
                [limits.max_time / _T_SCALE],
            ]
        )
        self._lbx, self._ubx = lbx, ubx
        du = us[:, 1:] - us[:, :-1]
        rough = ca.sum1(ca.sum2((du / _U_SCALE[:, None]) ** 2)) / n
        self._f_rough = ca.Function('roughness', [x], [rough])
        f_obj = x[-1] + control_smoothing * rough
        nlp = {'x': x, 'p': p, 'f': f_obj, 'g': g}
        lam = ca.SX.sym('lam_g', g.shape[0])
        # grad_p of the Lagrangian: what -lam_p is (the envelope derivative), for benchmarks
        self._grad_p_lagrangian = ca.Function(
            'grad_p_lagrangian', [x, p, lam], [ca.gradient(f_obj + ca.dot(lam, g), p)]
        )
        self.n_variables, self.n_constraints = int(x.shape[0]), int(g.shape[0])
        base = {
            'ipopt.print_level': 0,
            'ipopt.sb': 'yes',
            'print_time': False,
            'ipopt.tol': 1e-9,
            'ipopt.constr_viol_tol': 1e-9,
            'ipopt.acceptable_tol': 1e-6,
            'ipopt.max_iter': max_iter,
            'ipopt.max_wall_time': float(max_wall_time),
            'ipopt.mu_strategy': 'adaptive',
            'ipopt.linear_solver': 'mumps',
            'calc_lam_p': True,
        }
        base.update({f'ipopt.{k}': v for k, v in (ipopt_options or {}).items()})
        t0 = time.perf_counter()
        cold = dict(base, **{'ipopt.max_iter': min(max_iter, COLD_START_MAX_ITER)})
        self._cold = ca.nlpsol('maneuver', 'ipopt', nlp, cold)
        warm = dict(base)
        warm.update(
            {
                'ipopt.warm_start_init_point': 'yes',
                'ipopt.warm_start_bound_push': 1e-9,
                'ipopt.warm_start_bound_frac': 1e-9,
                'ipopt.warm_start_slack_bound_push': 1e-9,
                'ipopt.warm_start_slack_bound_frac': 1e-9,
                'ipopt.warm_start_mult_bound_push': 1e-9,
                'ipopt.mu_init': 1e-6,
            }
        )
        self._warm = ca.nlpsol('maneuver_warm', 'ipopt', nlp, warm)
        self.build_time = time.perf_counter() - t0
        self._f_trim_res = ca.Function('trim_res', [x, p], [g[self._g_trim]])

    # ------------------------------------------------------------------------------------------
    def _path_points(self, ys, n):
        """States where the path constraints hold: nodes (or only the end nodes) and midpoints."""
        mids = [(ys[:, i] + ys[:, i + 1]) / 2 for i in range(n)]
        if not self.path_at_nodes:
            return [ys[:, 0]] + mids + [ys[:, n]]
        pts = [ys[:, 0]]
        for i in range(n):
            pts += [mids[i], ys[:, i + 1]]
        return pts

    def path_times(self, final_time):
        """Times (s) of the path-constraint points."""
        n = self.intervals
        if not self.path_at_nodes:
            s = np.concatenate([[0.0], (np.arange(n) + 0.5) / n, [1.0]])
        else:
            s = np.arange(2 * n + 1) / (2 * n)
        return s * final_time

    def parameters(self, design, heading_change):
        """NLP parameter vector from a design mapping and the heading change (rad)."""
        return np.array([float(design[k]) for k in PARAMETER_NAMES[:-1]] + [heading_change])

    def initial_guess(self, level_trim, turn_trim, speed, heading_change, time_guess=None):
        """
        A cold start: level trim at both ends, a steady turn trim in between.

        Parameters
        ----------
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
            The scaled NLP start vector.
        """
        n = self.intervals
        zl, zt = np.asarray(level_trim, float), np.asarray(turn_trim, float)
        if time_guess is None:
            # the turn trim's yaw rate in body axes is R^T (0, 0, Omega)
            omega = float(np.hypot(zt[7], zt[8]) or 0.1)
            time_guess = heading_change / omega + 1.0
        yaw = heading_change * np.linspace(0.0, 1.0, n + 1)
        radius = speed * time_guess / heading_change
        y = np.zeros((N_STATES, n + 1))
        y[0], y[1] = radius * np.sin(yaw), radius * (1.0 - np.cos(yaw))
        y[3:12] = zt[:9, None]
        y[3:12, 0], y[3:12, n] = zl[:9], zl[:9]
        y[5] = yaw
        u = np.tile(zt[9:15, None], (1, n))
        x = np.concatenate(
            [
                (y / _Y_SCALE[:, None]).ravel(order='F'),
                (u / _U_SCALE[:, None]).ravel(order='F'),
                zl[9:15] / _U_SCALE,
                zl[9:15] / _U_SCALE,
                [time_guess / _T_SCALE],
            ]
        )
        return np.clip(x, self._lbx, self._ubx)

    def predict(self, result, p):
        """
        A warm-start point for parameters p from a solution at other parameters.

        The trajectory is kept and its speeds and positions are scaled by the ratio of the design
        speeds (the first-order effect of a speed change on a turn at that speed).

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
        x = result.vector.copy()
        if result.parameters is None:
            return x
        k = PARAMETER_NAMES.index('speed')
        ratio = float(p[k] / result.parameters[k])
        if ratio != 1.0:
            y = x[: self._ny].reshape((N_STATES, self.intervals + 1), order='F')
            y[[0, 1, 6, 7, 8], :] *= ratio
            x[: self._ny] = y.ravel(order='F')
        return x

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
            lbx[-1] = ubx[-1] = fixed_time / _T_SCALE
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
        n, lim = self.intervals, self.limits
        x = result.vector
        lam_x, lam_g = result.multipliers
        ctl = lim.controls
        y_rows = np.arange(self._ny).reshape((N_STATES, n + 1), order='F')
        u_rows = np.concatenate(
            [
                np.arange(self._ny, self._ny + self._nu).reshape((N_CONTROLS, n), order='F'),
                (self._ny + self._nu + np.arange(2 * N_CONTROLS)).reshape(
                    (N_CONTROLS, 2), order='F'
                ),
            ],
            axis=1,
        )
        bounds = {
            'thrust_max': (u_rows[0], _U_SCALE[0], ctl.thrust_max, 'N'),
            'cavitator_angle_max': (u_rows[1], _U_SCALE[1], ctl.cavitator_angle_max, 'rad'),
            'fin_angle_max': (u_rows[2:6].ravel(), _U_SCALE[2], ctl.fin_angle_max, 'rad'),
            'depth_excursion': (y_rows[STATE_INDEX['z']], _Y_SCALE[2], lim.depth_excursion, 'm'),
            'max_roll': (y_rows[STATE_INDEX['roll'], 1:n], _Y_SCALE[3], lim.max_roll, 'rad'),
            'max_roll_rate': (y_rows[STATE_INDEX['p']], _Y_SCALE[9], lim.max_roll_rate, 'rad/s'),
            'max_turn_rate': (
                y_rows[[STATE_INDEX['q'], STATE_INDEX['r']]].ravel(),
                _Y_SCALE[10],
                lim.max_turn_rate,
                'rad/s',
            ),
        }
        out = {}
        for name, (rows, scale, value, units) in bounds.items():
            v = np.abs(x[rows] * scale)
            k = int(np.argmax(v))
            near = np.abs(v - value) <= 1e-6 * max(1.0, value)
            out[name] = {
                'limit': float(value),
                'extreme': float(v[k]),
                'units': units,
                'multiplier': float(np.abs(lam_x[rows][near]).max()) if near.any() else 0.0,
            }
        n_path = len(self.path)
        g_rows = self._g_path.start + np.arange(n_path * self._n_points).reshape(
            (self._n_points, n_path)
        )
        values = result.margins_by_row
        groups = {}
        for i, c in enumerate(self.path):
            groups.setdefault(c.limit, []).append(i)
        for name, idx in groups.items():
            cons = [self.path[i] for i in idx]
            lo = np.array([c.lower for c in cons])[:, None]
            hi = np.array([c.upper for c in cons])[:, None]
            v = values[idx]
            dist = np.minimum(v - lo, hi - v)  # >= 0 inside
            j = np.unravel_index(int(np.argmin(dist)), dist.shape)
            bound = hi[j[0], 0] if hi[j[0], 0] - v[j] <= v[j] - lo[j[0], 0] else lo[j[0], 0]
            tol = 1e-6 * max(1.0, abs(bound)) if np.isfinite(bound) else 0.0
            near = dist <= tol
            rows = g_rows[:, idx].T
            out[name] = {
                'limit': float(bound),
                'extreme': float(v[j]),
                'units': cons[0].units,
                'multiplier': float(np.abs(lam_g[rows[near]]).max()) if near.any() else 0.0,
            }
        rot = out['max_memory_rotation']  # the row is the square of the documented quantity
        rot['limit'], rot['extreme'] = np.sqrt(rot['limit']), np.sqrt(max(rot['extreme'], 0.0))
        rot['units'] = 'rad'
        return out

    def _result(self, sol, st, p, wall):
        n = self.intervals
        x = np.asarray(sol['x']).ravel()
        y = x[: self._ny].reshape((N_STATES, n + 1), order='F') * _Y_SCALE[:, None]
        off = self._ny + self._nu
        u = x[self._ny : off].reshape((N_CONTROLS, n), order='F') * _U_SCALE[:, None]
        tf = float(x[-1] * _T_SCALE)
        points = self._path_points(y, n)
        path = np.zeros((len(self.path), self._n_points))
        depth = np.zeros(self._n_points)
        for i, pt in enumerate(points):
            pv, dv = self._f_path(pt, p)
            path[:, i] = np.asarray(pv).ravel()
            depth[i] = float(dv)
        node_path = np.column_stack(
            [np.asarray(self._f_path(y[:, i], p)[0]).ravel() for i in range(n + 1)]
        )
        tr = np.asarray(self._f_trim_res(x, p)).ravel() * np.tile(_TRIM_SCALE[:12], 2)

        lam_p = np.asarray(sol['lam_p']).ravel() * _T_SCALE
        status = st['return_status']
        ok = status in ('Solve_Succeeded', 'Solved_To_Acceptable_Level')
        result = ManeuverResult(
            success=bool(ok),
            status=status,
            time=tf,
            objective=float(sol['f']) * _T_SCALE,
            iterations=int(st['iter_count']),
            solve_time=wall,
            t=np.linspace(0.0, tf, n + 1),
            states={k: y[i] for i, k in enumerate(STATE_NAMES)},
            controls={k: u[i] for i, k in enumerate(CONTROL_NAMES)},
            start_controls=dict(zip(CONTROL_NAMES, x[off : off + 6] * _U_SCALE)),
            end_controls=dict(zip(CONTROL_NAMES, x[off + 6 : off + 12] * _U_SCALE)),
            margins={**margins(self.path, path), 'planing_depth': depth},
            trim_residual_norm=(float(np.linalg.norm(tr[:12])), float(np.linalg.norm(tr[12:]))),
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
