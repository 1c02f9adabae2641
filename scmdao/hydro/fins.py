"""
Fin loads: a public-theory substitute for the reference's fin tables (SPEC section 4).

Each fin is a thin symmetric wedge of half-angle epsilon, span L_fin and chord c, rooted on the
fuselage at station x_fin and azimuth d_i (a unit vector of the body cross-plane). Its wetted
span is the part of the fin line outside the cavity circle at x_fin (exact intersection with the
offset circle). On the wetted part:

- each face at incidence a carries the supercavitating flat-plate normal force
  C_2D(a) = (1 + sigma) 2 pi sin a / (4 + pi sin a) for a > 0, and nothing when ventilated;
  a wedge at incidence alpha has faces at epsilon + alpha and epsilon - alpha, so
  C_N = [C_2D(eps + alpha) - C_2D(eps - alpha)] cos eps and C_A = [C_2D(eps + alpha) +
  C_2D(eps - alpha)] sin eps;
- finite span: k_A = A_e / (1 + sqrt(1 + A_e^2)), A_e = wetted span / chord, on C_N and C_A;
- skin friction 0.031 / Re^(1/7) on both faces, and base drag sigma q t on the blunt base of
  thickness t = 2 c tan(eps), which sits at cavity pressure.

The force is applied at the fin's hydrodynamic centre, at station x_fin and the radius of the
wetted-span centroid; the moment of a fin about its own hydrodynamic centre (S11) is neglected.
The wet/dry switches are smoothed (softplus) with the widths of `ModelOptions`.
"""

import numpy as np

from scmdao.core import backend as bk

#: Azimuths of the four fins in the body cross-plane, as (b2, b3) components of the outward
#: span direction: fin 1 up, fin 2 starboard, fin 3 down, fin 4 port (a '+' tail). Fins 2 and 4
#: carry the lift of level flight; each fin's deflection is a right-hand rotation about its own
#: outward span axis, so equal lift on 2 and 4 needs delta_F2 = -delta_F4 (SPEC section 2).
FIN_DIRECTIONS = ((0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0))


def face_coefficient(a, sigma, width=None):
    """
    Normal-force coefficient of one face of a supercavitating plate at incidence a.

    Parameters
    ----------
    a : float or expression
        Face incidence (rad); the face is ventilated (no force) for a <= 0.
    sigma : float or expression
        Cavitation number.
    width : float or None
        Softplus width for the ventilation switch (rad); None for the sharp switch.

    Returns
    -------
    float or expression
        C_2D(a) = (1 + sigma) 2 pi sin a+ / (4 + pi sin a+), a+ the (smoothed) positive part.
    """
    ap = bk.fmax(a, 0.0) if width is None else bk.softplus(a, width)
    s = bk.sin(ap)
    return (1.0 + sigma) * 2.0 * np.pi * s / (4.0 + np.pi * s)


def wetted_span(direction, offset, cavity_radius, root_radius, span, width=None):
    """
    Immersion and wetted span of a fin from the intersection of its span line with the cavity.

    Parameters
    ----------
    direction : tuple
        (b2, b3) unit vector of the fin's outward span direction.
    offset : tuple
        (b2, b3) offset of the cavity-section centre from the body axis at the fin station (m).
    cavity_radius : float or expression
        Cavity radius at the fin station (m).
    root_radius : float or expression
        Body radius at the fin root (m).
    span : float or expression
        Fin span (m).
    width : float or None
        Smoothing width (m) of the clip of the wetted span to [0, span]; None for sharp.

    Returns
    -------
    tuple
        ``(immersion, wetted, centroid_radius)``: the signed immersion d_F (span length outside
        the cavity, negative when the whole fin is inside it), the wetted span in [0, span], and
        the radius of the centre of the wetted part (m).
    """
    p = direction[0] * offset[0] + direction[1] * offset[1]
    e2 = offset[0] ** 2 + offset[1] ** 2
    disc = cavity_radius**2 - e2 + p * p
    # disc <= 0 only if the fin line misses the cavity circle (body far outside its cavity).
    # The floor keeps sqrt differentiable when the line is far outside the circle.
    disc = bk.softplus(disc, 1.0e-6) + 1.0e-12 if width is not None else bk.fmax(disc, 0.0)
    r_out = p + bk.sqrt(disc)
    immersion = root_radius + span - r_out
    if width is None:
        wet = bk.fmin(bk.fmax(immersion, 0.0), span)
    else:
        wet = bk.smooth_clip(immersion, 0.0, span, width)
    return immersion, wet, root_radius + span - 0.5 * wet


def fin_load(
    index,
    deflection,
    velocity,
    rates,
    station,
    root_radius,
    span,
    chord,
    offset,
    cavity_radius,
    sigma,
    env,
    opts,
):
    """
    Force and moment about the nose of fin ``index`` (0-based), in body axes.

    Parameters
    ----------
    index : int
        Fin number minus one (0..3), see `FIN_DIRECTIONS`.
    deflection : float or expression
        delta_Fi (rad).
    velocity, rates : tuple
        Body-axis velocity of the nose (m/s) and angular velocity (rad/s).
    station : float or expression
        x_fin (m aft of the nose).
    root_radius, span, chord : float or expression
        Body radius at the root, L_fin and c_fin (m).
    offset : tuple
        Cavity-centre offset at the fin station (m).
    cavity_radius : float or expression
        Cavity radius at the fin station (m).
    sigma : float or expression
        Cavitation number.
    env : Environment
        Water properties.
    opts : ModelOptions
        Wedge angle and smoothing widths.

    Returns
    -------
    dict
        ``force``, ``moment`` (tuples), ``immersion``, ``wetted_span``, ``incidence``.
    """
    d2, d3 = FIN_DIRECTIONS[index]
    w_span = opts.fin_span_width if opts.smooth else None
    w_face = opts.fin_face_width if opts.smooth else None
    immersion, wet, rbar = wetted_span((d2, d3), offset, cavity_radius, root_radius, span, w_span)
    point = (-station, rbar * d2, rbar * d3)
    vel = bk.add(velocity, bk.cross(rates, point))
    span_dir = (0.0, d2, d3)
    n0 = bk.cross((1.0, 0.0, 0.0), span_dir)
    cd, sd = bk.cos(deflection), bk.sin(deflection)
    normal = bk.add(bk.scale(cd, n0), (sd, 0.0, 0.0))
    chord_dir = bk.sub((cd, 0.0, 0.0), bk.scale(sd, n0))
    alpha = bk.atan2(bk.dot(vel, normal), bk.dot(vel, chord_dir))
    eps = opts.fin_wedge_half_angle
    c_plus = face_coefficient(eps + alpha, sigma, w_face)
    c_minus = face_coefficient(eps - alpha, sigma, w_face)
    c_n = (c_plus - c_minus) * np.cos(eps)
    c_a = (c_plus + c_minus) * np.sin(eps)
    aspect = wet / chord
    k_a = aspect / (1.0 + bk.sqrt(1.0 + aspect * aspect))
    vel2 = bk.dot(vel, vel)
    reynolds = bk.sqrt(vel2) * chord / env.kinematic_viscosity
    c_f = 0.031 / reynolds ** (1.0 / 7.0)
    c_base = sigma * 2.0 * np.tan(eps)
    qs = 0.5 * env.water_density * vel2 * chord * wet
    force = bk.add(
        bk.scale(-qs * k_a * c_n, normal),
        bk.scale(-qs * (k_a * c_a + 2.0 * c_f + c_base), chord_dir),
    )
    return {
        'force': force,
        'moment': bk.cross(point, force),
        'immersion': immersion,
        'wetted_span': wet,
        'incidence': alpha,
    }
