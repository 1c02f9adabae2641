"""Mass model of the body of revolution (SPEC section 1)."""

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import quad

from scmdao.geometry.design import make_design, nominal_design
from scmdao.geometry.mass import DENSITY, mass_moments, mass_properties

# Table I of the reference, written out here on purpose (not read from the package).
L_CONE, L_VEH, L_AFT = 1.2, 4.0, 0.08
R_VEH, R_NOSE, R_AFT = 0.1, 0.02, 0.05
L_FUS = L_VEH - L_CONE - L_AFT  # 2.72 m


def _radius(x):
    """Nominal body radius at station x aft of the nose (piecewise linear)."""
    if x < L_CONE:
        return R_NOSE + (R_VEH - R_NOSE) * x / L_CONE
    if x < L_CONE + L_FUS:
        return R_VEH
    return R_AFT


def _pieces():
    return [(0.0, L_CONE), (L_CONE, L_CONE + L_FUS), (L_CONE + L_FUS, L_VEH)]


def _integrate(fun):
    """Integral of fun(x, r) over the nominal body, segment by segment (adaptive quadrature)."""
    return sum(
        quad(lambda x: fun(x, _radius(x)), a, b, epsabs=0.0, epsrel=1e-13)[0] for a, b in _pieces()
    )


def _hand_volumes():
    """Frustum + two cylinders, and their centroid stations aft of the nose."""
    r1, r2 = R_NOSE, R_VEH
    v_cone = np.pi * L_CONE * (r1**2 + r1 * r2 + r2**2) / 3.0
    # centroid of a frustum measured from its r1 end
    x_cone = L_CONE * (r1**2 + 2 * r1 * r2 + 3 * r2**2) / (4 * (r1**2 + r1 * r2 + r2**2))
    v_fus = np.pi * R_VEH**2 * L_FUS
    x_fus = L_CONE + L_FUS / 2
    v_aft = np.pi * R_AFT**2 * L_AFT
    x_aft = L_CONE + L_FUS + L_AFT / 2
    return (v_cone, v_fus, v_aft), (x_cone, x_fus, x_aft)


def test_nominal_mass_and_mass_centre():
    mp = mass_properties(nominal_design())
    assert mp.mass == pytest.approx(150.0, abs=1e-9)
    assert abs(mp.x_cm - 2.31) < 0.03


def test_nominal_volume_matches_frustum_plus_cylinders():
    (v_cone, v_fus, v_aft), _ = _hand_volumes()
    mp = mass_properties()
    assert mp.volume == pytest.approx(v_cone + v_fus + v_aft, rel=1e-12)
    # the uniform density is the nominal 150 kg over that volume (SPEC: about 1475 kg/m^3)
    assert DENSITY == pytest.approx(150.0 / (v_cone + v_fus + v_aft), rel=1e-12)
    assert DENSITY == pytest.approx(1475.0, abs=1.0)


def test_nominal_mass_centre_matches_hand_first_moment():
    vols, xs = _hand_volumes()
    x_cm = sum(v * x for v, x in zip(vols, xs)) / sum(vols)
    assert mass_properties().x_cm == pytest.approx(x_cm, rel=1e-12)


def test_nominal_inertia_matches_quadrature():
    """Axial: int rho pi r^4 / 2 dx; transverse about the nose: int rho pi r^2 (x^2 + r^2/4) dx."""
    mp = mass_properties()
    i_ax = DENSITY * _integrate(lambda x, r: np.pi * r**4 / 2.0)
    i_tr = DENSITY * _integrate(lambda x, r: np.pi * r**2 * (x**2 + r**2 / 4.0))
    i_cm = DENSITY * _integrate(lambda x, r: np.pi * r**2 * ((x - mp.x_cm) ** 2 + r**2 / 4.0))
    assert mp.inertia_axial == pytest.approx(i_ax, rel=1e-10)
    assert mp.inertia_transverse == pytest.approx(i_tr, rel=1e-10)
    assert_allclose(np.diag(mp.inertia), [i_ax, i_tr, i_tr], rtol=1e-10)
    assert_allclose(np.diag(mp.inertia_cm), [i_ax, i_cm, i_cm], rtol=1e-10)
    assert_allclose(mp.inertia - np.diag(np.diag(mp.inertia)), 0.0, atol=0.0)


def test_pure_cylinder_inertia():
    # nose and aft radii equal to the fuselage radius: a solid cylinder of length L, radius R
    d = make_design(nose_radius=0.1, aft_radius=0.1)
    mp = mass_properties(d)
    big_r, big_l = 0.1, 4.0
    m = DENSITY * np.pi * big_r**2 * big_l
    assert mp.mass == pytest.approx(m, rel=1e-12)
    assert mp.volume == pytest.approx(np.pi * big_r**2 * big_l, rel=1e-12)
    assert mp.x_cm == pytest.approx(big_l / 2, rel=1e-12)
    assert mp.inertia_axial == pytest.approx(m * big_r**2 / 2, rel=1e-12)
    # about a transverse axis through the end face centre
    assert mp.inertia_transverse == pytest.approx(m * (big_r**2 / 4 + big_l**2 / 3), rel=1e-12)
    # and about the mass centre
    assert mp.inertia_cm[1, 1] == pytest.approx(m * (big_r**2 / 4 + big_l**2 / 12), rel=1e-10)


def test_cone_only_with_nose_radius_equal_radius_is_cylinder_in_front():
    # make_design(nose_radius=0.1): the cone becomes a cylinder, the aft tube stays.
    mp = mass_properties(make_design(nose_radius=0.1))
    v_main = np.pi * 0.1**2 * (4.0 - 0.08)
    v_aft = np.pi * 0.05**2 * 0.08
    assert mp.volume == pytest.approx(v_main + v_aft, rel=1e-12)
    x_cm = (v_main * (4.0 - 0.08) / 2 + v_aft * (4.0 - 0.04)) / (v_main + v_aft)
    assert mp.x_cm == pytest.approx(x_cm, rel=1e-12)


def test_first_moment_matrix(rng):
    mp = mass_properties()
    r_cm = np.array([-mp.x_cm, 0.0, 0.0])
    s_p = mp.first_moment
    assert_allclose(s_p, -s_p.T, atol=0.0)
    for _ in range(5):
        v = rng.normal(size=3)
        assert_allclose(s_p @ v, mp.mass * np.cross(r_cm, v), rtol=1e-13, atol=1e-12)


def test_mass_moments_accept_casadi_symbols():
    names = ('cone_length', 'length', 'aft_length', 'radius', 'nose_radius', 'aft_radius')
    syms = [ca.SX.sym(n) for n in names]
    fun = ca.Function('mass', syms, list(mass_moments(*syms)))
    d = nominal_design()
    d.update(length=4.3, radius=0.12, cone_length=1.0)
    vals = [d[n] for n in names]
    num = mass_moments(*vals)
    sym = [float(v) for v in fun(*vals)]
    assert_allclose(sym, num, rtol=1e-13)


def test_mass_scales_with_volume():
    """Doubling every length at fixed density multiplies mass by 8 and x_cm by 2."""
    base = dict(cone_length=1.2, length=4.0, aft_length=0.08)
    base.update(radius=0.1, nose_radius=0.02, aft_radius=0.05)
    m1, x1, ia1, it1 = mass_moments(**base)
    m2, x2, ia2, it2 = mass_moments(**{k: 2 * v for k, v in base.items()})
    assert m2 == pytest.approx(8 * m1, rel=1e-12)
    assert x2 == pytest.approx(2 * x1, rel=1e-12)
    assert ia2 == pytest.approx(32 * ia1, rel=1e-12)
    assert it2 == pytest.approx(32 * it1, rel=1e-12)
