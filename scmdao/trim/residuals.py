"""
Trim residuals of the reference's eq. 32 (SPEC section 6), written once.

A trim is a steady state: every body-axis derivative is zero. Its residual stacks the momentum
equations (S1) with v' = w' = 0, the body velocity against the desired earth velocity, the body
angular velocity against the desired earth angular velocity, and zero sideslip. Level trim:
v^E = (V, 0, 0), w^E = 0. Level turn at load factor n: w^E = (0, 0, Omega) with
Omega = (g / V) sqrt(n^2 - 1), a turn to port.
"""

from collections import OrderedDict

import numpy as np

from scmdao.config import registry
from scmdao.core import backend as bk
from scmdao.dynamics.eom import implicit
from scmdao.dynamics.kinematics import rotation_matrix
from scmdao.dynamics.states import CONTROLS, STATES

#: The trim unknowns by element name (attitude, body velocity and rates, and the six controls,
#: the order of `registry.TRIM_UNKNOWNS`): name -> (units, description).
TRIM_UNKNOWNS = OrderedDict(
    (n, {**STATES, **CONTROLS}[n]) for n in registry.element_names(registry.TRIM_UNKNOWNS)
)
N_TRIM_UNKNOWNS = len(TRIM_UNKNOWNS)
#: Index of each trim unknown by element name.
TRIM_INDEX = {n: i for i, n in enumerate(TRIM_UNKNOWNS)}
#: Slice of each group of `registry.TRIM_UNKNOWNS` (attitude, ..., fin_angles) in the vector.
TRIM_SLICES = registry.slices(registry.TRIM_UNKNOWNS)
#: The controls in the vector of trim unknowns.
CONTROL_SLICE = slice(TRIM_INDEX['thrust'], N_TRIM_UNKNOWNS)

#: The 13 residuals by element name: name -> units (the order of `registry.TRIM_RESIDUALS`).
TRIM_RESIDUALS = OrderedDict((e, q.units) for q in registry.TRIM_RESIDUALS for e in q.elements)
N_TRIM_RESIDUALS = len(TRIM_RESIDUALS)


def turn_rate(speed, load_factor, gravity):
    """
    Turn rate of a level turn, Omega = (g / V) sqrt(n^2 - 1) (rad/s).

    Parameters
    ----------
    speed : float or expression
        V (m/s).
    load_factor : float or expression
        n >= 1.
    gravity : float
        g (m/s^2).

    Returns
    -------
    float or expression
        Omega.
    """
    return gravity / speed * bk.sqrt(load_factor**2 - 1.0)


def trim_state(unknowns):
    """The 12-entry state of a trim (position zero) from the 15 trim unknowns."""
    zero = 0.0 * unknowns[0]
    return [zero, zero, zero, *unknowns[: CONTROL_SLICE.start]]


def trim_control(unknowns):
    """The six controls of a trim from the 15 trim unknowns."""
    return list(unknowns[CONTROL_SLICE])


def trim_residuals(vehicle, speed, omega, unknowns, heading=0.0):
    """
    The 13 trim residuals.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float or expression
        Desired speed V (m/s).
    omega : float or expression
        Desired earth-axis turn rate Omega (rad/s); 0 for level flight.
    unknowns : sequence
        The 15 trim unknowns in `TRIM_UNKNOWNS` order.
    heading : float or expression
        Direction chi of the desired earth velocity V (cos chi, sin chi, 0) (rad).

    Returns
    -------
    list
        Residuals in `TRIM_RESIDUALS` order.
    """
    state = trim_state(unknowns)
    control = trim_control(unknowns)
    zero = [0.0 * unknowns[0]] * 12
    res = implicit(vehicle, zero, state, control)
    rot = rotation_matrix(unknowns[0], unknowns[1], unknowns[2])
    rt = bk.transpose(rot)
    v_des = bk.matvec(rt, (speed * bk.cos(heading), speed * bk.sin(heading), 0.0))
    w_des = bk.matvec(rt, (0.0, 0.0, omega))
    out = [-r for r in res[6:12]]
    out += [unknowns[3 + i] - v_des[i] for i in range(3)]
    out += [unknowns[6 + i] - w_des[i] for i in range(3)]
    out.append(unknowns[4])
    return out


def initial_guess(speed, thrust=1.0e4, omega=0.0):
    """
    A starting point for the trim unknowns: wings level, straight ahead, small deflections.

    Parameters
    ----------
    speed : float
        V (m/s).
    thrust : float
        Thrust guess (N).
    omega : float
        Turn rate (rad/s).

    Returns
    -------
    ndarray
        Shape (15,).
    """
    z = np.zeros(N_TRIM_UNKNOWNS)
    z[TRIM_INDEX['u']] = speed
    z[TRIM_INDEX['r']] = omega
    z[TRIM_INDEX['thrust']] = thrust
    z[TRIM_INDEX['cavitator_angle']] = 0.03
    z[TRIM_INDEX['fin_angle_2']], z[TRIM_INDEX['fin_angle_4']] = 0.01, -0.01
    return z
