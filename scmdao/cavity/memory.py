"""
Cavity memory: where the cavity section around a body station is centred (SPEC section 3).

By Logvinovich's principle each section stays centred where the cavitator was when the section
formed, a delay tau = x / V ago, and drifts upward by buoyancy. Expanding the nose path about the
present instant,

    p_N(t - tau) = p_N(t) - tau R v + (tau^2 / 2) R (w x v) + O(tau^2 v', tau^3),

so the centre of the section at station x, relative to the body axis point at x and in body axes, is

    e^B = x b1 - tau v + (tau^2 / 2) (w x v) + (g tau^2 / 2) R^T i3.

Only its components on b2 and b3 matter (the section is a circle in the cross-plane). What is
neglected (the acceleration v', the change of speed and depth along the delay, and the deflection
of the cavity axis by the cavitator lift) is listed in docs/model.md.
"""

from scmdao.core import backend as bk


def section_offset(x, velocity, rates, up_body, gravity):
    """
    Lateral offset (b2, b3) of the cavity-section centre from the body axis at station x.

    Parameters
    ----------
    x : float or expression
        Station aft of the cavitator (m).
    velocity : tuple
        Body-axis velocity of the cavitator (m/s).
    rates : tuple
        Body-axis angular velocity (rad/s).
    up_body : tuple
        The earth's up direction i3 in body axes, R^T i3.
    gravity : float
        g (m/s^2).

    Returns
    -------
    tuple
        ``(e2, e3)``, metres: positive e3 means the cavity centre lies above the body axis.
    """
    speed = bk.norm(velocity)
    tau = x / speed
    curv = bk.cross(rates, velocity)
    drift = 0.5 * gravity * tau * tau
    e2 = -tau * velocity[1] + 0.5 * tau * tau * curv[1] + drift * up_body[1]
    e3 = -tau * velocity[2] + 0.5 * tau * tau * curv[2] + drift * up_body[2]
    return e2, e3
