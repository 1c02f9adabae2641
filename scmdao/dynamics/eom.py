"""
The six-degree-of-freedom equations of motion about the nose P (SPEC equation S1).

    l' + w x l - s = 0,           l = m v + S_P^T w = m (v + w x r_cm)
    h' + v x l + w x h - m_P = 0,  h = S_P v + J_P w = m r_cm x v + J_P w

plus the kinematics: position' = R v, Euler rates from w. `implicit` returns the residual
f(y', y, u) = 0 used by the trim and the collocation; `explicit` returns y' = F(y, u) for
simulation. Both take floats or CasADi symbols.
"""

import casadi as ca
import numpy as np

from scmdao.core import backend as bk
from scmdao.dynamics.kinematics import euler_rates, rotation_matrix
from scmdao.dynamics.loads import loads
from scmdao.dynamics.states import N_STATES


def _parts(vehicle, state, control):
    roll, pitch, yaw = state[3], state[4], state[5]
    vel = (state[6], state[7], state[8])
    rates = (state[9], state[10], state[11])
    m = vehicle.mass
    r_cm = (-vehicle.x_cm, 0.0, 0.0)
    inertia = (vehicle.inertia_axial, vehicle.inertia_transverse, vehicle.inertia_transverse)
    lin = bk.scale(m, bk.add(vel, bk.cross(rates, r_cm)))
    ang = bk.add(bk.scale(m, bk.cross(r_cm, vel)), tuple(inertia[i] * rates[i] for i in range(3)))
    ld = loads(vehicle, state, control)
    rot = rotation_matrix(roll, pitch, yaw)
    kin_pos = bk.matvec(rot, vel)
    kin_att = euler_rates(roll, pitch, rates)
    # right-hand sides of the momentum equations
    f_lin = bk.sub(ld['force'], bk.cross(rates, lin))
    f_ang = bk.sub(bk.sub(ld['moment'], bk.cross(vel, lin)), bk.cross(rates, ang))
    return m, r_cm, inertia, kin_pos, kin_att, f_lin, f_ang, ld


def implicit(vehicle, state_rate, state, control):
    """
    Residual f(y', y, u) of the equations of motion; zero on a solution.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    state_rate, state : sequence
        y' and y, 12 entries each.
    control : sequence
        u, 6 entries.

    Returns
    -------
    list
        12 residuals: position kinematics (m/s), attitude kinematics (rad/s), linear momentum
        (N), angular momentum (N m), in state order.
    """
    m, r_cm, inertia, kin_pos, kin_att, f_lin, f_ang, _ = _parts(vehicle, state, control)
    vd = (state_rate[6], state_rate[7], state_rate[8])
    wd = (state_rate[9], state_rate[10], state_rate[11])
    ldot = bk.scale(m, bk.add(vd, bk.cross(wd, r_cm)))
    hdot = bk.add(bk.scale(m, bk.cross(r_cm, vd)), tuple(inertia[i] * wd[i] for i in range(3)))
    res = [state_rate[i] - kin_pos[i] for i in range(3)]
    res += [state_rate[3 + i] - kin_att[i] for i in range(3)]
    res += [ldot[i] - f_lin[i] for i in range(3)]
    res += [hdot[i] - f_ang[i] for i in range(3)]
    return res


def explicit(vehicle, state, control):
    """
    State derivative y' = F(y, u).

    The momentum equations are solved in closed form: with the mass centre on the axis and a
    body of revolution, J_cm = J_P - m (|r|^2 I - r r^T) is diagonal and
    w' = J_cm^-1 (f_ang - r_cm x f_lin), v' = f_lin / m - w' x r_cm.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    state : sequence
        y, 12 entries.
    control : sequence
        u, 6 entries.

    Returns
    -------
    list
        y', 12 entries in state order.
    """
    m, r_cm, inertia, kin_pos, kin_att, f_lin, f_ang, _ = _parts(vehicle, state, control)
    j_cm = (inertia[0], inertia[1] - m * r_cm[0] ** 2, inertia[2] - m * r_cm[0] ** 2)
    rhs = bk.sub(f_ang, bk.cross(r_cm, f_lin))
    wd = tuple(rhs[i] / j_cm[i] for i in range(3))
    vd = bk.sub(bk.scale(1.0 / m, f_lin), bk.cross(wd, r_cm))
    return [*kin_pos, *kin_att, *vd, *wd]


def state_derivative(vehicle, state, control):
    """
    Numeric state derivative as a numpy array (the public, float-only convenience form).

    Parameters
    ----------
    vehicle : Vehicle
        A numeric vehicle.
    state : array_like
        12 states.
    control : array_like
        6 controls.

    Returns
    -------
    ndarray
        Shape (12,).
    """
    y = np.asarray(state, dtype=float).reshape(-1)
    u = np.asarray(control, dtype=float).reshape(-1)
    if y.size != N_STATES or u.size != 6:
        raise ValueError(f'state must have 12 entries and control 6, got {y.size} and {u.size}')
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(u))):
        raise ValueError(f'state and control must be finite, got state={y}, control={u}')
    return np.array([float(v) for v in explicit(vehicle, list(y), list(u))])


def casadi_functions(vehicle, sym=ca.SX):
    """
    CasADi functions of the equations of motion for a fixed numeric vehicle.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    sym : type
        ``casadi.SX`` (default) or ``casadi.MX``.

    Returns
    -------
    tuple
        ``(implicit_fun, explicit_fun)``: ``f(ydot, y, u) -> res`` and ``F(y, u) -> ydot``.
    """
    y = sym.sym('y', N_STATES)
    yd = sym.sym('ydot', N_STATES)
    u = sym.sym('u', 6)
    ys = [y[i] for i in range(N_STATES)]
    yds = [yd[i] for i in range(N_STATES)]
    us = [u[i] for i in range(6)]
    f_imp = ca.Function(
        'eom_implicit',
        [yd, y, u],
        [ca.vertcat(*implicit(vehicle, yds, ys, us))],
        ['ydot', 'y', 'u'],
        ['residual'],
    )
    f_exp = ca.Function(
        'eom_explicit', [y, u], [ca.vertcat(*explicit(vehicle, ys, us))], ['y', 'u'], ['ydot']
    )
    return f_imp, f_exp
