"""Attitude: rotation matrix and Euler-angle rates for the conventions of `states`."""

from scmdao.core import backend as bk


def rotation_matrix(roll, pitch, yaw):
    """
    Body-to-earth rotation R = Rz(yaw) Ry(-pitch) Rx(roll), as a tuple of rows (a^E = R a^B).

    Parameters
    ----------
    roll, pitch, yaw : float or expression
        Euler angles (rad); pitch positive nose up.

    Returns
    -------
    tuple
        3x3 matrix as a tuple of row tuples.
    """
    cf, sf = bk.cos(roll), bk.sin(roll)
    ct, st = bk.cos(pitch), bk.sin(pitch)
    cp, sp = bk.cos(yaw), bk.sin(yaw)
    rz = ((cp, -sp, 0.0), (sp, cp, 0.0), (0.0, 0.0, 1.0))
    ry = ((ct, 0.0, -st), (0.0, 1.0, 0.0), (st, 0.0, ct))
    rx = ((1.0, 0.0, 0.0), (0.0, cf, -sf), (0.0, sf, cf))
    return bk.matmul(rz, bk.matmul(ry, rx))


def euler_rates(roll, pitch, rates):
    """
    Euler-angle rates from the body angular velocity (singular at pitch = +-90 deg).

    Parameters
    ----------
    roll, pitch : float or expression
        Roll and pitch (rad).
    rates : tuple
        Body angular velocity (p, q, r) (rad/s).

    Returns
    -------
    tuple
        (roll rate, pitch rate, yaw rate) (rad/s).
    """
    p, q, r = rates
    cf, sf = bk.cos(roll), bk.sin(roll)
    ct, tt = bk.cos(pitch), bk.tan(pitch)
    qr = q * sf + r * cf
    return (p - qr * tt, r * sf - q * cf, qr / ct)
