"""
Disk cavitator force in three dimensions (SPEC equations S6, S7).

The pressure resultant on a disk lies along its normal: with alpha_N the angle between the disk
normal n and the velocity of the cavitator centre, S6-S7 give drag q A C_d cos^2(alpha_N) and lift
q A C_d sin(alpha_N) cos(alpha_N), whose sum is the vector -q A C_d cos(alpha_N) n. Taking
cos(alpha_N) = (v . n) / |v| from the 3-D velocity gives the incidence in both the pitch and the
yaw plane at once, with no angle to compute.
"""

import numpy as np

from scmdao.cavity.cavity import drag_coefficient
from scmdao.core import backend as bk


def disk_normal(deflection):
    """
    Unit normal of the cavitator disk in body axes for a pitch-plane deflection.

    Positive deflection tilts the disk face downward, so that its force has an upward (+b3)
    component in forward flight.

    Parameters
    ----------
    deflection : float or expression
        delta_N (rad).

    Returns
    -------
    tuple
        The normal ``(cos d, 0, -sin d)``.
    """
    return (bk.cos(deflection), 0.0 * deflection, -bk.sin(deflection))


def cavitator_force(velocity, deflection, diameter, sigma, water_density):
    """
    Force on the disk cavitator, in body axes, acting at the cavitator centre N.

    Parameters
    ----------
    velocity : tuple
        Body-axis velocity of N (m/s).
    deflection : float or expression
        delta_N (rad).
    diameter : float or expression
        d_c (m).
    sigma : float or expression
        Cavitation number.
    water_density : float
        rho_w (kg/m^3).

    Returns
    -------
    tuple
        The force (N): ``-0.5 rho |v|^2 A_N C_d(sigma, 0) cos(alpha_N) n``.
    """
    n = disk_normal(deflection)
    area = np.pi * diameter**2 / 4.0
    speed = bk.norm(velocity)
    mag = 0.5 * water_density * area * drag_coefficient(sigma) * speed * bk.dot(velocity, n)
    return bk.scale(-mag, n)
