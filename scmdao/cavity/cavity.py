"""
Disk cavitator drag and the Logvinovich cavity (SPEC equations S4, S5, S8, S9).

All functions take floats, numpy arrays or CasADi symbols.
"""

from scmdao.core import backend as bk

#: Zero-cavitation-number drag coefficient of a disk, C_do (S5).
CD0 = 0.815
#: Exponent of the Logvinovich section law (S8).
KAPPA = 0.85
#: r_o = 1.92 d_c / 2: radius of the section at the end of the near-cavitator region (S8).
R0_FACTOR = 1.92
#: Smoothing floor of the bracket of S8, where the cavity closes (dimensionless).
CLOSURE_WIDTH = 1.0e-4


def cavitation_number(speed, env):
    """
    Cavitation number sigma = (p_inf - p_c) / (0.5 rho_w V^2), (S4).

    Parameters
    ----------
    speed : float or expression
        Speed of the cavitator through the water (m/s).
    env : Environment
        Depth, pressures and density.

    Returns
    -------
    float or expression
        sigma (dimensionless).
    """
    return (env.ambient_pressure - env.cavity_pressure) / (0.5 * env.water_density * speed**2)


def drag_coefficient(sigma):
    """Disk cavitator drag coefficient at zero incidence, C_d(sigma, 0) = C_do (1 + sigma), (S5)."""
    return CD0 * (1.0 + sigma)


def max_radius(cavitator_diameter, sigma):
    """Largest cavity radius r_max = (d_c/2) sqrt(C_d(sigma, 0) / sigma) (m), (S8)."""
    return 0.5 * cavitator_diameter * bk.sqrt(drag_coefficient(sigma) / sigma)


def initial_radius(cavitator_diameter):
    """Radius r_o = 1.92 d_c / 2 (m) at which the main-body law of S8 starts."""
    return 0.5 * R0_FACTOR * cavitator_diameter


def half_length(cavitator_diameter, sigma):
    """Logvinovich half-length L_k = (d_c/2)(1.92/sigma - 3) (m): station of the widest section."""
    return 0.5 * cavitator_diameter * (R0_FACTOR / sigma - 3.0)


def _bracket(cavitator_diameter, sigma, x):
    rmax = max_radius(cavitator_diameter, sigma)
    ratio = initial_radius(cavitator_diameter) ** 2 / rmax**2
    z = 1.0 - x / half_length(cavitator_diameter, sigma)
    # |z|^(2/kappa) written as (z^2)^(1/kappa): the same value, smooth at z = 0 for kappa < 2.
    zp = (z * z) ** (1.0 / KAPPA)
    return rmax, ratio, z, zp, 1.0 - (1.0 - ratio) * zp


def section_radius(cavitator_diameter, sigma, x, smooth=True):
    """
    Cavity radius at distance x behind the cavitator in steady flight, (S8) with t/t_max = x/L_k.

    r_c = r_max sqrt(1 - (1 - r_o^2/r_max^2) |1 - x/L_k|^(2/kappa)).

    Past closure the bracket is negative and the section does not exist. With ``smooth=True`` the
    bracket is floored by a softplus of width `CLOSURE_WIDTH`, so a closed cavity gives a radius
    near zero (and any clearance constraint is violated) instead of NaN; with ``smooth=False``
    the radius is exactly 0 there.

    Parameters
    ----------
    cavitator_diameter : float or expression
        d_c (m).
    sigma : float or expression
        Cavitation number.
    x : float or expression
        Distance behind the cavitator (m), x >= 0.
    smooth : bool
        Smooth floor at closure (default) or the sharp one.

    Returns
    -------
    float or expression
        r_c (m).
    """
    rmax, _, _, _, br = _bracket(cavitator_diameter, sigma, x)
    # (+1e-12 keeps the square root differentiable far past closure)
    br = bk.softplus(br, CLOSURE_WIDTH) + 1e-12 if smooth else bk.fmax(br, 0.0)
    return rmax * bk.sqrt(br)


def section_radius_rate(cavitator_diameter, sigma, x, speed, smooth=True):
    """
    Rate of change dr_c/dt (m/s) of the section now at x behind the cavitator, (S9).

    dr_c/dt = (r_max^2 / r_c) (1/(kappa t_max)) (1 - r_o^2/r_max^2) (1 - t/t_max)
              |1 - t/t_max|^(2(1-kappa)/kappa),   t = x/V,  t_max = L_k/V.

    Negative behind the widest section (the cavity contracts there).

    Parameters
    ----------
    cavitator_diameter, sigma, x : float or expression
        As in `section_radius`.
    speed : float or expression
        V (m/s).
    smooth : bool
        Passed on to `section_radius`.

    Returns
    -------
    float or expression
        dr_c/dt (m/s).
    """
    rmax, ratio, z, _, _ = _bracket(cavitator_diameter, sigma, x)
    rc = section_radius(cavitator_diameter, sigma, x, smooth=smooth)
    tmax = half_length(cavitator_diameter, sigma) / speed
    zpow = (z * z) ** ((1.0 - KAPPA) / KAPPA)
    return rmax**2 / rc / (KAPPA * tmax) * (1.0 - ratio) * z * zpow


def wall_slope(cavitator_diameter, sigma, x, smooth=True):
    """Slope dr_c/dx of the steady cavity wall at x (dimensionless): (S9) divided by V."""
    return section_radius_rate(cavitator_diameter, sigma, x, 1.0, smooth=smooth)
