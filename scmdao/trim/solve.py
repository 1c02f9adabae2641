"""
The standalone lowest-thrust trim: a small NLP solved by IPOPT through CasADi.

The trim has 15 unknowns and 13 residuals; as in the reference, the two free directions are
chosen by the design problem, here by minimizing thrust (the trim that maximizes range) under
the configurational constraints S22 to S25 and the control limits. The NLP is built once per
(environment, options, limits) and re-solved with the design and speed as parameters.
"""

from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from scmdao.config import registry
from scmdao.config.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.config.limits import DEFAULT_LIMITS, PLANING_DEPTH_RATIO, ControlLimits
from scmdao.config.model_options import DEFAULT_OPTIONS, ModelOptions
from scmdao.core.arguments import boolean, instance, optional_number, vector
from scmdao.core.errors import number
from scmdao.core.solver_stop import stop_option
from scmdao.core.threads import after_ipopt_loaded
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import (
    DESIGN_VARIABLES,
    FIXED_PARAMETERS,
    Design,
    design_or_none,
    make_design,
)
from scmdao.trim.constraints import as_list, configuration_constraints
from scmdao.trim.residuals import (
    CONTROL_SLICE,
    N_TRIM_RESIDUALS,
    N_TRIM_UNKNOWNS,
    TRIM_INDEX,
    TRIM_SLICES,
    TRIM_UNKNOWNS,
    initial_guess,
    trim_residuals,
    turn_rate,
)

__all__ = [
    'PARAMETER_NAMES',
    'PLANING_DEPTH_RATIO',
    'TRIM_STARTS',
    'TrimError',
    'TrimResult',
    'configuration_constraints',
    'feasible_or_unconstrained_trim',
    'start_guess',
    'trim',
]

PARAMETER_NAMES = (*DESIGN_VARIABLES, *FIXED_PARAMETERS)

#: Deterministic starts of the lowest-thrust trim, as (thrust (N), pitch (rad), cavitator
#: deflection (rad), lifting-fin deflection (rad)): the default wings-level guess, a high-thrust
#: guess near the cavitator limit, and nose-down and nose-up guesses with more fin lift (the
#: fin-supported and the planing branches; docs/model.md, "Trim"). `trim` solves from every one
#: and keeps the lowest-thrust feasible trim, so the result depends on the design alone.
TRIM_STARTS = (
    (1.0e4, 0.0, 0.03, 0.01),
    (2.0e4, 0.0, 0.06, 0.01),
    (1.5e4, -0.005, 0.02, 0.05),
    (2.5e4, 0.005, 0.0, 0.1),
)

#: Scales of the NLP's unknowns and residual rows: value / scale (`registry` ``nlp_ref``).
_X_SCALE = np.array(registry.flat(registry.TRIM_UNKNOWNS, 'scale'), dtype=float)
_RES_SCALE = np.array(registry.flat(registry.TRIM_RESIDUALS, 'scale'), dtype=float)
_THRUST = TRIM_INDEX['thrust']


class TrimError(ValueError):
    """A trim that could not be found or is infeasible; the message names the reason."""


def _constraint_rows():
    """The configurational constraints of the trim NLP (the registry's, at build time)."""
    return tuple(registry.applying(registry.CONFIGURATIONAL, registry.TRIM_SOLVE))


def _trim_nlp(env, opts, limits, constrained=True):
    """The trim NLP of (environment, options, limits), with the registry's constraints."""
    names = tuple(q.name for q in _constraint_rows()) if constrained else ()
    return _build_trim_nlp(env, opts, limits, bool(constrained), names)


def _unknown_bounds(limits):
    """Bounds of the trim NLP's unknowns: the registry's NLP box, controls from the limits."""
    lo_u, hi_u = limits.bounds()
    lower, upper = [], []
    for q in registry.TRIM_UNKNOWNS:
        if q.name in registry.CONTROL_UNKNOWNS:
            sl = slice(TRIM_SLICES[q.name].start - CONTROL_SLICE.start, None)
            lower += list(lo_u[sl][: q.shape])
            upper += list(hi_u[sl][: q.shape])
            continue
        for bounds, box, nlp_box in ((lower, q.lower, q.nlp_lower), (upper, q.upper, q.nlp_upper)):
            v = box if nlp_box is None else nlp_box
            bounds += list(v) if isinstance(v, tuple) else [v] * q.shape
    return np.array(lower, dtype=float), np.array(upper, dtype=float)


@lru_cache(maxsize=16)
def _build_trim_nlp(env, opts, limits, constrained, names):
    p = ca.SX.sym('p', len(PARAMETER_NAMES))
    speed = ca.SX.sym('speed')
    omega = ca.SX.sym('omega')
    x = ca.SX.sym('x', N_TRIM_UNKNOWNS)
    z = [x[i] * _X_SCALE[i] for i in range(N_TRIM_UNKNOWNS)]
    veh = Vehicle({n: p[i] for i, n in enumerate(PARAMETER_NAMES)}, env=env, opts=opts)
    res = trim_residuals(veh, speed, omega, z)
    cc = configuration_constraints(veh, z)
    rows = [q for q in _constraint_rows() if q.name in names]
    g_res = ca.vertcat(*[res[i] / _RES_SCALE[i] for i in range(N_TRIM_RESIDUALS)])
    # each constraint row is value / scale, and so are its bounds
    g_con = [v * (1.0 / q.scale) for q in rows for v in as_list(cc[q.name], q.shape)]
    g = ca.vertcat(g_res, *g_con) if constrained else g_res
    nlp = {'x': x, 'p': ca.vertcat(p, speed, omega), 'f': z[_THRUST] / _X_SCALE[_THRUST], 'g': g}
    solver = ca.nlpsol(
        'trim',
        'ipopt',
        nlp,
        {
            'ipopt.print_level': 0,
            'ipopt.sb': 'yes',
            'print_time': False,
            'ipopt.tol': 1e-12,
            'ipopt.constr_viol_tol': 1e-12,
            'ipopt.max_iter': 300,
            'ipopt.mu_strategy': 'adaptive',
            **stop_option(),  # a signal stops IPOPT at the end of an iteration
        },
    )
    after_ipopt_loaded()
    lo = [-np.inf if q.lower is None else q.lower for q in rows for _ in range(q.shape)]
    hi = [np.inf if q.upper is None else q.upper for q in rows for _ in range(q.shape)]
    scale = [q.scale for q in rows for _ in range(q.shape)]
    lbg = np.concatenate([np.zeros(N_TRIM_RESIDUALS), np.divide(lo, scale)])
    ubg = np.concatenate([np.zeros(N_TRIM_RESIDUALS), np.divide(hi, scale)])
    lbx, ubx = _unknown_bounds(limits)
    return solver, lbg, ubg, lbx / _X_SCALE, ubx / _X_SCALE


@dataclass
class TrimResult:
    """
    A solved trim.

    Attributes
    ----------
    success : bool
        True if IPOPT converged and every constraint holds.
    status : str
        IPOPT's return status.
    speed : float
        V (m/s).
    load_factor : float
        n (1 for level flight).
    turn_rate : float
        Omega (rad/s).
    unknowns : dict
        Trim unknowns by name (SI units, angles in rad).
    residual_norm : float
        Euclidean norm of the 13 unscaled residuals.
    constraints : dict
        ``fin_immersion_1..4``, ``cavity_clearance``, ``planing_depth``, ``planing_margin`` (m).
    iterations : int
        IPOPT iterations.
    feasible : bool
        True if the configurational constraints hold (whether or not they were imposed).
    vector : ndarray
        The 15 trim unknowns in `TRIM_UNKNOWNS` order.
    """

    success: bool
    status: str
    speed: float
    load_factor: float
    turn_rate: float
    unknowns: dict
    residual_norm: float
    constraints: dict
    iterations: int
    feasible: bool = True
    vector: np.ndarray = field(repr=False, default=None)

    @property
    def thrust(self):
        """Trim thrust delta_T (N)."""
        return self.unknowns['thrust']

    @property
    def cavitator_angle(self):
        """Cavitator deflection delta_N (rad)."""
        return self.unknowns['cavitator_angle']

    @property
    def fin_angles(self):
        """The four fin deflections (rad)."""
        return [self.unknowns[f'fin_angle_{i}'] for i in range(1, 5)]

    def summary(self):
        """A short human-readable table of the trim."""
        u = self.unknowns
        lines = [
            f'trim at V = {self.speed:.3f} m/s, n = {self.load_factor:.3f} '
            f'(turn rate {np.rad2deg(self.turn_rate):.3f} deg/s): '
            f'{"feasible" if self.success else "NOT FEASIBLE"} ({self.status})',
            f'  thrust          {u["thrust"]:12.2f} N',
            f'  cavitator angle {np.rad2deg(u["cavitator_angle"]):12.4f} deg',
            '  fin angles      '
            + '  '.join(f'{np.rad2deg(a):8.4f}' for a in self.fin_angles)
            + ' deg',
            f'  roll, pitch, yaw {np.rad2deg(u["roll"]):9.4f} {np.rad2deg(u["pitch"]):9.4f} '
            f'{np.rad2deg(u["yaw"]):9.4f} deg',
            f'  u, v, w         {u["u"]:10.4f} {u["v"]:10.4f} {u["w"]:10.4f} m/s',
            f'  residual norm   {self.residual_norm:12.3e}',
        ]
        for k, v in self.constraints.items():
            lines.append(f'  {k:22s}{v * 1000:10.3f} mm')
        return '\n'.join(lines)


def _design_params(design):
    d = design if isinstance(design, Design) else make_design(design)
    return d, np.array([getattr(d, n) for n in PARAMETER_NAMES])


def trim(
    design=None,
    speed=None,
    load_factor=1.0,
    env=DEFAULT_ENVIRONMENT,
    opts=DEFAULT_OPTIONS,
    limits=DEFAULT_LIMITS,
    guess=None,
    constrained=True,
    raise_on_failure=True,
    fallback=True,
    multistart=True,
):
    """
    Find the lowest-thrust trim of a design in level flight or in a level turn.

    Parameters
    ----------
    design : Design, Mapping or None
        The vehicle (nominal if None).
    speed : float or None
        Flight speed (m/s); default the design's ``speed``.
    load_factor : float
        Load factor n >= 1 of a level turn; 1 is straight level flight.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ControlLimits
        Control bounds.
    guess : array_like or None
        A starting point of the 15 trim unknowns, tried first (and, with ``multistart``, in
        addition to the deterministic starts).
    constrained : bool
        Impose the configurational constraints S22, S23, S25 (default). With False only the
        residuals and the control limits are imposed, and ``success`` then means a converged
        trim whose constraint values (reported) may be violated: what a design-space map needs.
    raise_on_failure : bool
        Raise `TrimError` when no feasible trim is found (default); otherwise return the
        result with ``success=False``.
    fallback : bool
        If no start succeeds, try again along deterministic paths (default): for a turn,
        from the design's own level trim; for a constrained trim, from the unconstrained one;
        for a turn, by continuation in the load factor from level flight (n = 1 to n in four
        steps).
    multistart : bool
        Solve from every start of `TRIM_STARTS` (and ``guess``) and keep the lowest-thrust
        successful trim (default), so that the result depends on the design alone; with False
        only from ``guess`` (or the first start).

    Returns
    -------
    TrimResult
        The trim.
    """
    # the door: every argument checked before any work (InputError names the one at fault)
    design = design_or_none('design', design)
    speed = optional_number('speed', speed, positive=True)
    load_factor = number('load_factor', load_factor, minimum=1.0)
    instance('env', env, Environment)
    instance('opts', opts, ModelOptions)
    instance('limits', limits, ControlLimits)
    guess = vector('guess', guess, N_TRIM_UNKNOWNS, optional=True)
    constrained, raise_on_failure = (
        boolean('constrained', constrained),
        boolean('raise_on_failure', raise_on_failure),
    )
    fallback, multistart = boolean('fallback', fallback), boolean('multistart', multistart)
    d, p = _design_params(design)
    speed = d.speed if speed is None else speed
    omega = float(turn_rate(speed, load_factor, env.gravity))
    starts = [] if guess is None else [np.asarray(guess, float)]
    if multistart or guess is None:
        chosen = TRIM_STARTS if multistart else TRIM_STARTS[:1]
        starts += [start_guess(speed, omega, start) for start in chosen]
    args = (d, p, speed, load_factor, omega, env, opts, limits, bool(constrained))
    results = [_solve(*args, z0) for z0 in starts]
    good = [r for r in results if r.success]
    if good:
        return min(good, key=lambda r: r.thrust)
    if fallback:
        again = _fallback(d, speed, load_factor, env, opts, limits, starts[0], constrained)
        if again is not None:
            return again
    result = results[0]
    if raise_on_failure:
        worst = {k: round(v, 6) for k, v in result.constraints.items()}
        raise TrimError(
            f'no feasible trim for V = {speed} m/s, n = {load_factor} from {len(starts)} '
            f'start(s): IPOPT status {result.status!r}, residual norm '
            f'{result.residual_norm:.3e}, constraints {worst} (fin immersions must be >= 0, '
            f'cavity_clearance and planing_margin <= 0); design {dict(d.as_dict())}'
        )
    return result


def start_guess(speed, omega, start):
    """
    The 15 trim unknowns of one deterministic start.

    Parameters
    ----------
    speed : float
        V (m/s).
    omega : float
        Turn rate (rad/s).
    start : tuple
        ``(thrust, pitch, cavitator deflection, lifting-fin deflection)``, an entry of
        `TRIM_STARTS`.

    Returns
    -------
    ndarray
        Shape (15,).
    """
    thrust, pitch, cav, fin = start
    z = initial_guess(speed, thrust=thrust, omega=omega)
    z[TRIM_INDEX['pitch']], z[TRIM_INDEX['cavitator_angle']] = pitch, cav
    z[TRIM_INDEX['fin_angle_2']], z[TRIM_INDEX['fin_angle_4']] = fin, -fin
    return z


def feasible_or_unconstrained_trim(design, **kwargs):
    """
    The lowest-thrust trim that meets S22-S25 where one exists; else the unconstrained one.

    Parameters
    ----------
    design : Design or Mapping
        The vehicle.
    **kwargs
        Further arguments of `trim` (not ``constrained`` or ``raise_on_failure``).

    Returns
    -------
    TrimResult
        The constrained trim if it succeeded; otherwise the trim under the residuals and the
        control limits alone (its violations in ``constraints``, ``success`` False if that
        did not converge either).
    """
    r = trim(design, raise_on_failure=False, **kwargs)
    return r if r.success else trim(design, constrained=False, raise_on_failure=False, **kwargs)


def _solve(d, p, speed, load_factor, omega, env, opts, limits, constrained, z0):
    """One IPOPT solve of the trim NLP from z0, as a `TrimResult`."""
    solver, lbg, ubg, lbx, ubx = _trim_nlp(env, opts, limits, constrained)
    pp = np.concatenate([p, [speed, omega]])
    x0 = np.clip(z0 / _X_SCALE, lbx, ubx)
    sol = solver(x0=x0, p=pp, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
    stats = solver.stats()
    z = np.asarray(sol['x']).ravel() * _X_SCALE
    veh = Vehicle(d.as_dict(), env=env, opts=opts)
    res = np.array([float(r) for r in trim_residuals(veh, speed, omega, list(z))])
    cc = configuration_constraints(veh, list(z))
    cons, feasible = {}, True
    for q in _constraint_rows():
        for name, v in zip(q.elements, as_list(cc[q.name], q.shape), strict=True):
            cons[name] = float(v)
            feasible &= (q.lower is None or v >= q.lower - 1e-9) and (
                q.upper is None or v <= q.upper + 1e-9
            )
        if q.name == 'cavity_clearance':  # h_p is reported next to S22, before its margin
            cons['planing_depth'] = float(cc['planing_depth'])
    cons.setdefault('planing_depth', float(cc['planing_depth']))
    feasible = bool(feasible)
    resnorm = float(np.linalg.norm(res))
    ok = bool(stats['success']) and (feasible or not constrained) and resnorm < 1e-6
    return TrimResult(
        success=ok,
        status=stats['return_status'],
        speed=speed,
        load_factor=float(load_factor),
        turn_rate=omega,
        unknowns={n: float(z[i]) for i, n in enumerate(TRIM_UNKNOWNS)},
        residual_norm=resnorm,
        constraints=cons,
        iterations=int(stats['iter_count']),
        feasible=feasible,
        vector=z,
    )


def _fallback(d, speed, load_factor, env, opts, limits, z0, constrained):
    """The second tries of `trim`: a successful `TrimResult`, or None."""

    def attempt(guess, n, con):
        return trim(
            d,
            speed,
            n,
            env,
            opts,
            limits,
            guess=guess,
            constrained=con,
            raise_on_failure=False,
            fallback=False,
            multistart=False,
        )

    starts = []
    if load_factor > 1.0:
        # the design's own level trim, as the start of the turn's: where the turn trim holds a
        # control at its limit (the cavitator, at C-active's optimum) the deterministic starts
        # and the unconstrained continuation below can all end on the other, high-thrust
        # branch, while the level trim is in the right one (docs/solver_notes.md 2.10)
        level = trim(
            d,
            speed,
            1.0,
            env,
            opts,
            limits,
            constrained=constrained,
            raise_on_failure=False,
            fallback=False,
        )
        if level.success:
            r = attempt(level.vector, load_factor, constrained)
            if r.success:
                return r
        z = None
        for n in np.linspace(1.0, load_factor, 5)[:-1]:
            r = attempt(z, float(n), False)
            if not r.success:
                break
            z = r.vector
        else:
            starts.append(z)
    # the unconstrained solve from z0 is the one that just failed: not again
    for start in ([z0] if constrained else []) + starts:
        if constrained:
            r = attempt(start, load_factor, False)
            if not r.success:
                continue
            start = r.vector
        r = attempt(start, load_factor, constrained)
        if r.success:
            return r
    return None
