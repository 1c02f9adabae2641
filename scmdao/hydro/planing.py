"""
Planing of the afterbody on the cavity wall (SPEC equations S12 to S15).

The afterbody is the aft end of the cylindrical fuselage (station L_veh - L_aft, radius R_veh).
With e the offset of the cavity-section centre from the body axis there (from the memory model),
the immersion is h_p = |e| + r - r_c and the clearance Delta = r_c - r. Contact is on the side
opposite the cavity centre; the wall pushes the body toward the centre, along e_hat = e/|e|.
The planing frame is n1 = b1, n3 = -e_hat (into the wall), n2 = n3 x n1 = b1 x e_hat.

Planing angle (quasi-steady): sin(alpha_p) = (v_a . (-e_hat) - dr_c/dt) / V, the approach speed
of the afterbody toward the wall, including the contraction of the cavity there, over the speed
(Dzielski and Kurdila's (w - Rdot_c)/V in 3-D). The wall cannot pull: sin(alpha_p) is floored
at zero. Wetted length l_p = h_p / tan(alpha_p), capped at the fuselage length.

S15 as printed in the spec is dimensionally inconsistent in its last term; the consistent form
used here is ``- 16 r Delta sqrt(Delta / h_p)``, the only one whose 1/sqrt(h_p) terms cancel so
that the moment vanishes as h_p -> 0 (docs/model.md gives the check).
"""

import numpy as np

from scmdao.core import backend as bk


def _atan_minus_u_over_u2(u):
    """(atan(u) - u) / u^2, with its series below u = 1e-2 (no cancellation, smooth)."""
    exact = (bk.atan(u) - u) / (u * u + 1e-300)
    series = -u / 3.0 + u**3 / 5.0 - u**5 / 7.0
    return bk.if_else(u < 1e-2, series, exact)


def planing_load(
    velocity,
    rates,
    station,
    radius,
    offset,
    cavity_radius,
    cavity_rate,
    max_wetted_length,
    env,
    opts,
):
    """
    Force and moment about the nose of the planing afterbody, in body axes.

    Parameters
    ----------
    velocity, rates : tuple
        Body-axis velocity of the nose (m/s) and angular velocity (rad/s).
    station : float or expression
        Afterbody station aft of the nose (m).
    radius : float or expression
        Afterbody radius r (m).
    offset : tuple
        (b2, b3) offset of the cavity centre from the axis at the afterbody (m).
    cavity_radius, cavity_rate : float or expression
        Cavity radius r_c (m) and its rate dr_c/dt (m/s) at the afterbody.
    max_wetted_length : float or expression
        Cap of the wetted length (m).
    env : Environment
        Water properties.
    opts : ModelOptions
        Smoothing of the contact switch.

    Returns
    -------
    dict
        ``force``, ``moment`` (tuples), ``depth`` (signed h_p, m), ``angle`` (alpha_p, rad),
        ``wetted_length`` (m).
    """
    smooth = opts.smooth
    e_len = bk.sqrt(offset[0] ** 2 + offset[1] ** 2 + opts.planing_offset_width**2)
    eh2, eh3 = offset[0] / e_len, offset[1] / e_len
    e_hat = (0.0 * eh2, eh2, eh3)
    depth = e_len + radius - cavity_radius
    # A floor of 1e-12 m keeps sqrt(h) differentiable where the contact is far off; the sharp
    # model multiplies every planing load by the exact switch h_p > 0 instead.
    h = (bk.softplus(depth, opts.planing_depth_width) if smooth else bk.fmax(depth, 0.0)) + 1e-12
    gate = 1.0 if smooth else bk.if_else(depth > 0.0, 1.0, 0.0)
    # Delta = r_c - r must stay positive for S12-S15; it is floored (smoothly, or sharply at
    # 1e-9 m) where the cavity is no wider than the body, a state S22 already excludes.
    if smooth:
        gap_floor = opts.planing_depth_width
        delta = bk.softplus(cavity_radius - radius, gap_floor) + gap_floor
    else:
        delta = bk.fmax(cavity_radius - radius, 1e-9)
    point = (-station, 0.0, 0.0)
    vel_a = bk.add(velocity, bk.cross(rates, point))
    speed = bk.norm(vel_a)
    approach = -bk.dot(vel_a, e_hat) - cavity_rate
    s_raw = approach / speed
    sin_a = bk.softplus(s_raw, opts.planing_angle_width) if smooth else bk.fmax(s_raw, 0.0)
    sin_a = bk.fmin(sin_a, 0.5)
    cos_a = bk.sqrt(1.0 - sin_a * sin_a)
    tan_geo = sin_a / cos_a
    tan_a = bk.sqrt(tan_geo * tan_geo + (h / max_wetted_length) ** 2)
    rho, r = env.water_density, radius
    hf = (r + h) / (r + 2.0 * h)
    big = np.pi * rho * cavity_radius**2 * speed**2
    # S12 normal force, S13 moment of the pressure about the afterbody point.
    f_p = big * sin_a * cos_a * hf * (1.0 - (delta / (delta + h)) ** 2)
    m_p = big * cos_a**2 * hf * h * h / (delta + h)
    # S14 friction force and S15 friction moment.
    l_p = h / tan_a
    reynolds = speed * l_p / env.kinematic_viscosity + 1.0
    c_dp = 0.031 / reynolds ** (1.0 / 7.0)
    q = 0.5 * rho * speed**2 * cos_a**2 * c_dp
    u_c = bk.sqrt(h / delta)
    u_s = bk.fmin(2.0 / r * bk.sqrt(delta * h), 0.999)
    area = 4.0 * r * (delta / tan_a) * ((1.0 + u_c**2) * bk.atan(u_c) - u_c) + (
        r**3 / (2.0 * delta * tan_a)
    ) * ((u_s**2 - 0.5) * bk.asin(u_s) + 0.5 * u_s * bk.sqrt(1.0 - u_s**2))
    f_f = q * area
    k = r * r + 2.0 * r * delta + 2.0 * delta * delta
    arm = 8.0 * k * _atan_minus_u_over_u2(u_c) + 8.0 / 3.0 * (2.0 * delta + r) * delta * u_c
    m_f = q * arm * l_p
    n2 = bk.cross((1.0, 0.0, 0.0), e_hat)
    f_p, f_f, m_p, m_f = gate * f_p, gate * f_f, gate * m_p, gate * m_f
    force = bk.add(bk.scale(f_p, e_hat), (-f_f, 0.0, 0.0))
    moment = bk.add(bk.cross(point, force), bk.scale(m_p + m_f, n2))
    return {
        'force': force,
        'moment': moment,
        'depth': depth,
        'angle': bk.asin(sin_a),
        'wetted_length': l_p,
        'normal_force': f_p,
        'friction_force': f_f,
    }
