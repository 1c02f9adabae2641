"""Cavitation number, cavitator drag, Logvinovich cavity and cavity memory (SPEC S4-S9)."""

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose

from scmdao.cavity import cavity as cav
from scmdao.cavity.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.cavity.memory import section_offset

D_C = 0.08  # nominal cavitator diameter (m)
V = 78.0  # nominal speed (m/s)
KAPPA = 0.85


def _sigma_hand(speed, rho=1000.0, g=9.81, h=0.5, p_atm=101325.0, p_c=2339.0):
    return (p_atm + rho * g * h - p_c) / (0.5 * rho * speed**2)


def _nominal():
    sigma = _sigma_hand(V)
    cd = 0.815 * (1 + sigma)
    r_max = D_C / 2 * np.sqrt(cd / sigma)
    l_k = D_C / 2 * (1.92 / sigma - 3)
    r_o = 1.92 * D_C / 2
    return sigma, cd, r_max, l_k, r_o


def _closure(sigma):
    """Station where the S8 bracket vanishes: |1 - x/L_k|^(2/kappa) = 1 / (1 - r_o^2/r_max^2)."""
    _, _, r_max, l_k, r_o = _nominal()
    return l_k * (1 + (1 - r_o**2 / r_max**2) ** (-KAPPA / 2))


def test_cavitation_number_default_environment():
    assert cav.cavitation_number(V, DEFAULT_ENVIRONMENT) == pytest.approx(_sigma_hand(V), rel=1e-14)
    # natural cavitation near the surface, the regime SPEC section 3 describes
    assert 0.03 < _sigma_hand(V) < 0.04


def test_cavitation_number_other_environment():
    env = Environment(water_density=1025.0, depth=3.0, cavity_pressure=5000.0)
    expected = _sigma_hand(112.0, rho=1025.0, h=3.0, p_c=5000.0)
    assert cav.cavitation_number(112.0, env) == pytest.approx(expected, rel=1e-14)
    assert env.ambient_pressure == pytest.approx(101325.0 + 1025.0 * 9.81 * 3.0, rel=1e-14)


@pytest.mark.parametrize('sigma', [0.0, 0.03, 0.5])
def test_drag_coefficient(sigma):
    assert cav.drag_coefficient(sigma) == pytest.approx(0.815 * (1 + sigma), rel=1e-15)


def test_max_radius_and_half_length():
    sigma, _, r_max, l_k, r_o = _nominal()
    assert cav.max_radius(D_C, sigma) == pytest.approx(r_max, rel=1e-14)
    assert cav.half_length(D_C, sigma) == pytest.approx(l_k, rel=1e-14)
    assert cav.initial_radius(D_C) == pytest.approx(r_o, rel=1e-15)


@pytest.mark.parametrize('smooth', [True, False])
def test_section_radius_end_points(smooth):
    sigma, _, r_max, l_k, r_o = _nominal()
    assert cav.section_radius(D_C, sigma, 0.0, smooth) == pytest.approx(r_o, rel=1e-9)
    assert cav.section_radius(D_C, sigma, l_k, smooth) == pytest.approx(r_max, rel=1e-9)


@pytest.mark.parametrize('smooth', [True, False])
def test_section_radius_hand_value(smooth):
    sigma, _, r_max, l_k, r_o = _nominal()
    x = 3.92  # the nominal afterbody station
    hand = r_max * np.sqrt(1 - (1 - r_o**2 / r_max**2) * abs(1 - x / l_k) ** (2 / KAPPA))
    assert cav.section_radius(D_C, sigma, x, smooth) == pytest.approx(hand, rel=1e-9)


def test_section_radius_is_largest_at_half_length():
    sigma, _, r_max, l_k, _ = _nominal()
    x = np.linspace(0.0, 0.99 * _closure(sigma), 2001)
    r = cav.section_radius(D_C, sigma, x)
    assert np.all(r <= r_max * (1 + 1e-12))
    assert abs(x[np.argmax(r)] - l_k) <= x[1] - x[0]


@pytest.mark.parametrize('a', [0.1, 0.7, 1.5, 2.0])
def test_section_radius_symmetric_about_half_length(a):
    sigma, _, _, l_k, _ = _nominal()
    assert a < l_k
    r_front = cav.section_radius(D_C, sigma, l_k - a)
    r_back = cav.section_radius(D_C, sigma, l_k + a)
    assert r_front == pytest.approx(r_back, rel=1e-12)


@pytest.mark.parametrize('frac', [0.05, 0.3, 0.8, 1.2, 1.6, 1.9])
def test_section_radius_rate_matches_finite_difference(frac):
    sigma, _, _, l_k, _ = _nominal()
    x = frac * l_k
    step = 1e-5
    drdx = (cav.section_radius(D_C, sigma, x + step) - cav.section_radius(D_C, sigma, x - step)) / (
        2 * step
    )
    # t = x / V, so dr/dt = V dr/dx
    rate = cav.section_radius_rate(D_C, sigma, x, V)
    assert rate == pytest.approx(V * drdx, rel=1e-7)
    assert cav.wall_slope(D_C, sigma, x) == pytest.approx(drdx, rel=1e-7)
    # the cavity grows ahead of the widest section and contracts behind it
    assert np.sign(rate) == (1.0 if frac < 1 else -1.0)


def test_section_radius_rate_is_zero_at_half_length():
    sigma, _, _, l_k, _ = _nominal()
    assert cav.section_radius_rate(D_C, sigma, l_k, V) == 0.0


def test_closed_cavity():
    sigma, _, r_max, l_k, _ = _nominal()
    x_close = _closure(sigma)
    assert x_close < 3 * l_k
    x = 3 * l_k  # well past closure
    r_smooth = cav.section_radius(D_C, sigma, x, smooth=True)
    # a micrometre-scale floor, against a cavity of r_max ~ 0.2 m: closed for any clearance check
    assert 0.0 < r_smooth < 1e-6
    assert cav.section_radius(D_C, sigma, x, smooth=False) == 0.0
    # just ahead of closure the cavity is still open in both models
    assert cav.section_radius(D_C, sigma, 0.95 * x_close, smooth=False) > 0.1 * r_max


def test_closure_depth_statement_of_spec():
    """SPEC S3: at 78 m/s the 4 m vehicle is inside its cavity at the tail at 0.5 m, not at 2 m."""
    for depth, inside in ((0.5, True), (2.0, False)):
        sigma = cav.cavitation_number(V, Environment(depth=depth))
        r_tail = cav.section_radius(D_C, sigma, 4.0, smooth=False)
        assert (r_tail > 0.05) == inside


def test_casadi_symbols_match_numpy():
    d, s, x, v = (ca.SX.sym(n) for n in ('d', 's', 'x', 'v'))
    fun = ca.Function(
        'cavity',
        [d, s, x, v],
        [
            cav.section_radius(d, s, x),
            cav.section_radius(d, s, x, smooth=False),
            cav.section_radius_rate(d, s, x, v),
            cav.cavitation_number(v, DEFAULT_ENVIRONMENT),
        ],
    )
    sigma = _sigma_hand(V)
    for xv in (0.0, 0.5, 2.0, 3.87, 6.0, 12.0):
        out = [float(o) for o in fun(D_C, sigma, xv, V)]
        ref = [
            cav.section_radius(D_C, sigma, xv),
            cav.section_radius(D_C, sigma, xv, smooth=False),
            cav.section_radius_rate(D_C, sigma, xv, V),
            cav.cavitation_number(V, DEFAULT_ENVIRONMENT),
        ]
        assert_allclose(out, ref, rtol=1e-12, atol=1e-15)


def test_casadi_derivative_of_radius_is_wall_slope():
    s, x = ca.SX.sym('s'), ca.SX.sym('x')
    r = cav.section_radius(D_C, s, x)
    dfun = ca.Function('dr', [s, x], [ca.jacobian(r, x)])
    sigma = _sigma_hand(V)
    for xv in (0.3, 1.0, 3.0, 3.9):
        assert float(dfun(sigma, xv)) == pytest.approx(cav.wall_slope(D_C, sigma, xv), rel=1e-10)


# ----------------------------------------------------------------------------------------------
# cavity memory
# ----------------------------------------------------------------------------------------------


def test_memory_straight_flight_at_incidence():
    """Rectilinear motion: the section at x is centred where the nose was x/V ago: -tau v."""
    vel = (77.9, 0.4, -1.3)
    speed = np.linalg.norm(vel)
    x = 3.87
    e2, e3 = section_offset(x, vel, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.0)
    tau = x / speed
    assert e2 == pytest.approx(-tau * 0.4, rel=1e-14)
    assert e3 == pytest.approx(+tau * 1.3, rel=1e-14)


def test_memory_buoyancy_drift():
    """No incidence, no rotation: only the upward drift g tau^2 / 2 along R^T i3."""
    up = (np.sin(0.1), np.cos(0.1) * np.sin(-0.3), np.cos(0.1) * np.cos(-0.3))
    x = 3.0
    e2, e3 = section_offset(x, (V, 0.0, 0.0), (0.0, 0.0, 0.0), up, 9.81)
    drift = 0.5 * 9.81 * (x / V) ** 2
    assert e2 == pytest.approx(drift * up[1], rel=1e-14)
    assert e3 == pytest.approx(drift * up[2], rel=1e-14)


@pytest.mark.parametrize('axis', [1, 2])
def test_memory_steady_turn_matches_circular_arc(axis):
    """
    Steady rotation at rate w about b2 (or b3) with v = V b1: the nose ran on a circle.

    In the present body axes (R(t)^T R(t - s) = exp(-s [w]x)) the nose was, tau ago, at
    -V sin(w tau)/w along b1 and +V (1 - cos(w tau))/w along (w x b1)/|w|. The memory model is
    the expansion to second order in tau, so the relative error is O((w tau)^2).
    """
    rate = 0.2
    rates = [0.0, 0.0, 0.0]
    rates[axis] = rate
    x = 3.87
    tau = x / V
    e = section_offset(x, (V, 0.0, 0.0), tuple(rates), (0.0, 0.0, 1.0), 0.0)
    lateral = np.cross(rates, [1.0, 0.0, 0.0]) / rate  # direction of w x b1
    exact = V * (1 - np.cos(rate * tau)) / rate * lateral
    assert_allclose(e, exact[1:], rtol=(rate * tau) ** 2, atol=1e-15)
    assert np.linalg.norm(e) > 0.0
