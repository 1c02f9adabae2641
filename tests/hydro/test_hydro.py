"""Cavitator (S6-S7), fins (section 4) and planing afterbody (S12-S15)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from scmdao.cavity import cavity as cav
from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.dynamics.vehicle import FIN_WEDGE_HALF_ANGLE, ModelOptions
from scmdao.hydro import fins
from scmdao.hydro.cavitator import cavitator_force, disk_normal
from scmdao.hydro.planing import planing_load

RHO = 1000.0
NU = 1.0e-6
V = 78.0
D_C = 0.08
SIGMA = cav.cavitation_number(V, DEFAULT_ENVIRONMENT)
SHARP = ModelOptions(smooth=False)
SMOOTH = ModelOptions()

# nominal fin geometry
X_FIN, R_ROOT, SPAN, CHORD = 3.87, 0.1, 0.2, 0.1
R_C_FIN = cav.section_radius(D_C, SIGMA, X_FIN)


def _cd():
    return 0.815 * (1 + SIGMA)


# ----------------------------------------------------------------------------------------------
# cavitator
# ----------------------------------------------------------------------------------------------


def test_cavitator_force_along_disk_normal(rng):
    for _ in range(20):
        vel = np.array([rng.uniform(40, 120), rng.normal(0, 5), rng.normal(0, 5)])
        delta = rng.uniform(-0.3, 0.3)
        f = np.array(cavitator_force(tuple(vel), delta, D_C, SIGMA, RHO))
        n = np.array(disk_normal(delta))
        assert np.linalg.norm(n) == pytest.approx(1.0, rel=1e-15)
        assert np.linalg.norm(np.cross(f, n)) <= 1e-12 * np.linalg.norm(f)
        # the disk is pushed back: the force opposes the normal
        assert f @ n < 0


def test_cavitator_zero_incidence_is_drag():
    f = cavitator_force((V, 0.0, 0.0), 0.0, D_C, SIGMA, RHO)
    drag = 0.5 * RHO * V**2 * (np.pi * D_C**2 / 4) * _cd()
    assert_allclose(f, (-drag, 0.0, 0.0), rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize('a, delta', [(0.0, 0.05), (0.04, 0.0), (0.03, 0.1), (-0.06, 0.02)])
def test_cavitator_lift_and_drag_at_incidence(a, delta):
    """
    Pitch-plane flow at body angle of attack a (velocity V (cos a, 0, -sin a)), deflection delta.

    The disk normal is (cos delta, 0, -sin delta): the cavitator incidence is alpha_N = delta - a.
    S7: D = q A C cos^2(alpha_N) along -v, L = q A C sin(alpha_N) cos(alpha_N) along the
    upward perpendicular to v.
    """
    vel = V * np.array([np.cos(a), 0.0, -np.sin(a)])
    f = np.array(cavitator_force(tuple(vel), delta, D_C, SIGMA, RHO))
    alpha_n = delta - a
    qac = 0.5 * RHO * V**2 * (np.pi * D_C**2 / 4) * _cd()
    drag_dir = -vel / V
    lift_dir = np.array([np.sin(a), 0.0, np.cos(a)])
    assert lift_dir @ drag_dir == pytest.approx(0.0, abs=1e-15)
    assert f @ drag_dir == pytest.approx(qac * np.cos(alpha_n) ** 2, rel=1e-13)
    assert f @ lift_dir == pytest.approx(
        qac * np.sin(alpha_n) * np.cos(alpha_n), rel=1e-12, abs=1e-9
    )
    assert f[1] == 0.0


def test_cavitator_positive_deflection_lifts():
    f = cavitator_force((V, 0.0, 0.0), 0.05, D_C, SIGMA, RHO)
    assert f[2] > 0.0


def test_cavitator_yaw_plane_incidence():
    """The same law in the yaw plane: sideslip b gives |side force| = q A C sin b cos b."""
    b = 0.05
    vel = (V * np.cos(b), V * np.sin(b), 0.0)
    f = np.array(cavitator_force(vel, 0.0, D_C, SIGMA, RHO))
    qac = 0.5 * RHO * V**2 * (np.pi * D_C**2 / 4) * _cd()
    side_dir = np.array([-np.sin(b), np.cos(b), 0.0])
    assert f @ side_dir == pytest.approx(qac * np.sin(b) * np.cos(b), rel=1e-12)
    assert f @ (-np.array(vel) / V) == pytest.approx(qac * np.cos(b) ** 2, rel=1e-13)


# ----------------------------------------------------------------------------------------------
# fins
# ----------------------------------------------------------------------------------------------


def _fin(i, deflection, vel, offset, opts, rates=(0.0, 0.0, 0.0), rc=R_C_FIN):
    return fins.fin_load(
        i,
        deflection,
        vel,
        rates,
        X_FIN,
        R_ROOT,
        SPAN,
        CHORD,
        offset,
        rc,
        SIGMA,
        DEFAULT_ENVIRONMENT,
        opts,
    )


def _all_fins(deflections, vel, offset, opts, rates=(0.0, 0.0, 0.0)):
    return [_fin(i, deflections[i], vel, offset, opts, rates) for i in range(4)]


@pytest.mark.parametrize('opts', [SHARP, SMOOTH], ids=['sharp', 'smooth'])
def test_fins_concentric_zero_incidence(opts):
    res = _all_fins((0.0,) * 4, (V, 0.0, 0.0), (0.0, 0.0), opts)
    spans = [r['wetted_span'] for r in res]
    # concentric: each fin pierces the circle at r_c; wetted = R_root + span - r_c
    assert_allclose(spans, R_ROOT + SPAN - R_C_FIN, rtol=1e-9)
    for r in res:
        f = np.array(r['force'])
        assert f[0] < 0.0  # drag only
        assert_allclose(f[1:], 0.0, atol=1e-12 * abs(f[0]))
    total_f = np.sum([r['force'] for r in res], axis=0)
    total_m = np.sum([r['moment'] for r in res], axis=0)
    assert_allclose(total_f[1:], 0.0, atol=1e-12 * abs(total_f[0]))
    scale = abs(total_f[0]) * X_FIN
    assert_allclose(total_m, 0.0, atol=1e-12 * scale)


def test_wetted_span_exact_circle_intersection():
    """Offset (0, e) of a circle of radius r_c: intersections at e + r_c (up), r_c - e (down),
    sqrt(r_c^2 - e^2) (sideways), by Pythagoras."""
    e = 0.02
    rc = R_C_FIN
    t_out = {0: e + rc, 1: np.sqrt(rc**2 - e**2), 2: rc - e, 3: np.sqrt(rc**2 - e**2)}
    for i, t in t_out.items():
        imm, wet, rbar = fins.wetted_span(fins.FIN_DIRECTIONS[i], (0.0, e), rc, R_ROOT, SPAN)
        assert imm == pytest.approx(R_ROOT + SPAN - t, rel=1e-12)
        assert wet == pytest.approx(R_ROOT + SPAN - t, rel=1e-12)
        assert rbar == pytest.approx(R_ROOT + SPAN - wet / 2, rel=1e-12)


def test_wetted_span_general_offset_against_root_finding():
    off = np.array([0.013, -0.021])
    rc = R_C_FIN
    for i, d in enumerate(fins.FIN_DIRECTIONS):
        d = np.array(d)
        t = brentq(lambda s: np.linalg.norm(s * d - off) - rc, 0.0, 1.0, xtol=1e-15)
        _, wet, _ = fins.wetted_span(tuple(d), tuple(off), rc, R_ROOT, SPAN)
        assert wet == pytest.approx(R_ROOT + SPAN - t, rel=1e-10), i


def test_wetted_span_clipped_to_span_and_zero():
    # cavity wider than the fin tip: dry fin, negative immersion, zero wetted span
    imm, wet, _ = fins.wetted_span((0.0, 1.0), (0.0, 0.0), 0.35, R_ROOT, SPAN)
    assert imm == pytest.approx(R_ROOT + SPAN - 0.35, rel=1e-12)
    assert imm < 0 and wet == 0.0
    # cavity narrower than the body: the whole span is wet
    _, wet, rbar = fins.wetted_span((0.0, 1.0), (0.0, 0.0), 0.08, R_ROOT, SPAN)
    assert wet == SPAN
    assert rbar == pytest.approx(R_ROOT + SPAN / 2, rel=1e-14)


def test_fins_offset_cavity_spans_differ_and_roll_appears():
    offset = (0.0, 0.02)
    res0 = _all_fins((0.0,) * 4, (V, 0.0, 0.0), offset, SHARP)
    spans = [r['wetted_span'] for r in res0]
    # cavity centre above the axis: top fin least wetted, bottom fin most, sides in between
    assert spans[0] < spans[1] < spans[2]
    assert spans[1] == pytest.approx(spans[3], rel=1e-14)
    # zero incidence, zero deflection: still no transverse force, even with unequal spans
    for r in res0:
        assert_allclose(r['force'][1:], 0.0, atol=1e-9)

    # equal deflections (roll sense): roll moment, different from the concentric one
    delta = 0.01
    roll_off = sum(r['moment'][0] for r in _all_fins((delta,) * 4, (V, 0, 0), offset, SHARP))
    roll_con = sum(r['moment'][0] for r in _all_fins((delta,) * 4, (V, 0, 0), (0, 0), SHARP))
    assert abs(roll_off) > 100.0  # N m, hundreds for 4 x ~1.4 kN at ~0.2 m
    assert abs(roll_off - roll_con) > 1.0

    # sideslip, zero deflection: fins 1 and 3 lift sideways at different radii -> roll
    vel = (V * np.cos(0.02), V * np.sin(0.02), 0.0)
    con = _all_fins((0.0,) * 4, vel, (0.0, 0.0), SHARP)
    off = _all_fins((0.0,) * 4, vel, offset, SHARP)
    assert abs(sum(r['moment'][0] for r in con)) < 1e-9 * abs(con[0]['force'][1]) * R_ROOT
    roll = sum(r['moment'][0] for r in off)
    # the bottom fin (3) is more wetted: its side force wins
    fy1, fy3 = off[0]['force'][1], off[2]['force'][1]
    assert abs(fy3) > abs(fy1) > 0.0
    rbar1 = R_ROOT + SPAN - off[0]['wetted_span'] / 2
    rbar3 = R_ROOT + SPAN - off[2]['wetted_span'] / 2
    # roll moment = (r x f) . b1 = y f_z - z f_y with z = +rbar1 (fin 1), -rbar3 (fin 3)
    assert roll == pytest.approx(-rbar1 * fy1 + rbar3 * fy3, rel=1e-10)
    assert abs(roll) > 1.0


def test_fin_deflection_is_right_hand_rotation_about_span():
    """Fin 4 (port, span +b2): +delta turns the leading edge down, the force is downward;
    fin 2 (starboard, span -b2): +delta turns it up, force upward; so delta_F2 = -delta_F4
    gives equal lift."""
    delta = 0.01
    f2 = _fin(1, delta, (V, 0, 0), (0, 0), SHARP)['force']
    f4 = _fin(3, delta, (V, 0, 0), (0, 0), SHARP)['force']
    f4m = _fin(3, -delta, (V, 0, 0), (0, 0), SHARP)['force']
    assert f2[2] > 0 > f4[2]
    assert_allclose(f4m, f2, rtol=1e-14)
    assert _fin(1, delta, (V, 0, 0), (0, 0), SHARP)['incidence'] == pytest.approx(delta)


def test_fin_force_by_hand():
    """Fin 2 (starboard) at incidence a in the pitch plane, concentric cavity, sharp switches,
    against the documented model written out: wedge faces eps +- a, k_A, friction, base drag."""
    a = 0.03
    vel = (V * np.cos(a), 0.0, -V * np.sin(a))  # flow from below: fin lift up
    r = _fin(1, 0.0, vel, (0.0, 0.0), SHARP)
    eps = FIN_WEDGE_HALF_ANGLE

    def c2d(x):
        return (1 + SIGMA) * 2 * np.pi * np.sin(x) / (4 + np.pi * np.sin(x)) if x > 0 else 0.0

    wet = R_ROOT + SPAN - R_C_FIN
    ae = wet / CHORD
    k_a = ae / (1 + np.sqrt(1 + ae**2))
    c_n = (c2d(eps + a) - c2d(eps - a)) * np.cos(eps)
    c_a = (c2d(eps + a) + c2d(eps - a)) * np.sin(eps)
    c_f = 0.031 / (V * CHORD / NU) ** (1 / 7)
    c_base = SIGMA * 2 * np.tan(eps)
    qs = 0.5 * RHO * V**2 * CHORD * wet
    expected = np.array([-qs * (k_a * c_a + 2 * c_f + c_base), 0.0, qs * k_a * c_n])
    assert r['incidence'] == pytest.approx(a, rel=1e-12)
    assert r['wetted_span'] == pytest.approx(wet, rel=1e-12)
    assert_allclose(r['force'], expected, rtol=1e-12, atol=1e-9)
    point = np.array([-X_FIN, -(R_ROOT + SPAN - wet / 2), 0.0])
    assert_allclose(r['moment'], np.cross(point, expected), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize('a', [0.01, 0.1, 0.4, 1.0])
def test_face_coefficient_formula(a):
    for sigma in (0.0, SIGMA, 0.2):
        expected = (1 + sigma) * 2 * np.pi * np.sin(a) / (4 + np.pi * np.sin(a))
        assert fins.face_coefficient(a, sigma) == pytest.approx(expected, rel=1e-14)


def test_face_coefficient_small_angle_limit():
    for a in (1e-3, 1e-4, 1e-6):
        ratio = fins.face_coefficient(a, SIGMA) / (np.pi / 2 * (1 + SIGMA) * a)
        # C = (pi/2)(1+sigma) a (1 - pi a / 4 + O(a^2))
        assert ratio == pytest.approx(1.0 - np.pi * a / 4, abs=a**2)


@pytest.mark.parametrize('a', [0.0, -1e-8, -0.1, -1.0])
def test_face_coefficient_ventilated(a):
    assert fins.face_coefficient(a, SIGMA) == 0.0
    # the smooth switch is small but positive, decaying like the softplus
    width = 2e-3
    c = fins.face_coefficient(a, SIGMA, width)
    assert 0.0 <= c <= (1 + SIGMA) * np.pi / 2 * width * np.log(2) * (1 + 1e-12)


# ----------------------------------------------------------------------------------------------
# planing
# ----------------------------------------------------------------------------------------------

X_A, R_A, L_MAX = 3.92, 0.1, 2.72
RC_A = 0.105  # cavity radius at the afterbody for these checks
W_DOWN = 2.0  # sink rate of the afterbody toward the lower cavity wall (m/s)
VEL_P = (V, 0.0, -W_DOWN)
# the model's documented switch widths made negligible, for exact comparison with S12-S15
EXACT = ModelOptions(smooth=False, planing_depth_width=1e-12, planing_offset_width=1e-12)


def _planing(e3, opts, vel=VEL_P, rc=RC_A, rate=0.0):
    return planing_load(
        vel, (0.0, 0.0, 0.0), X_A, R_A, (0.0, e3), rc, rate, L_MAX, DEFAULT_ENVIRONMENT, opts
    )


def _s12_to_s15(h, delta, vel=VEL_P, rc=RC_A, r=R_A):
    """Hand evaluation of S12-S15 (S15 with the dimensionally consistent last term)."""
    speed = np.linalg.norm(vel)
    sin_a = W_DOWN / speed
    cos_a = np.sqrt(1 - sin_a**2)
    tan_a = np.hypot(sin_a / cos_a, h / L_MAX)  # l_p = h / tan(alpha_p), capped near L_MAX
    hf = (r + h) / (r + 2 * h)
    s_p = np.pi * RHO * rc**2 * speed**2 * sin_a * cos_a * hf * (1 - (delta / (delta + h)) ** 2)
    m_p = np.pi * RHO * rc**2 * speed**2 * cos_a**2 * hf * h**2 / (delta + h)
    l_p = h / tan_a
    c_dp = 0.031 / (speed * l_p / NU) ** (1 / 7)
    q = 0.5 * RHO * speed**2 * cos_a**2 * c_dp
    u_c = np.sqrt(h / delta)
    u_s = 2 / r * np.sqrt(delta * h)
    s_pf = q * (
        4 * r * (delta / tan_a) * ((1 + u_c**2) * np.arctan(u_c) - u_c)
        + r**3
        / (2 * delta * tan_a)
        * ((u_s**2 - 0.5) * np.arcsin(u_s) + 0.5 * u_s * np.sqrt(1 - u_s**2))
    )
    bracket = (
        8 * (delta / h) * np.arctan(np.sqrt(h / delta)) * (r**2 + 2 * r * delta + 2 * delta**2)
        + 8 / 3 * (2 * delta + r) * np.sqrt(delta * h)
        - 8 * np.sqrt(delta / h) * (r**2 + 2 * delta**2)
        - 16 * r * delta * np.sqrt(delta / h)
    )
    m_pf = q * bracket * l_p
    return s_p, m_p, s_pf, m_pf, np.arcsin(sin_a)


@pytest.mark.parametrize('e3', [0.0, 0.001, 0.004, 0.00499])
def test_planing_zero_without_contact(e3):
    # h_p = |e| + r - r_c <= 0
    pl = _planing(e3, SHARP)
    # |e| is regularized by planing_offset_width (1e-5 m) near a concentric cavity
    e_len = np.hypot(e3, SHARP.planing_offset_width)
    assert pl['depth'] == pytest.approx(e_len + R_A - RC_A, rel=1e-12)
    assert pl['depth'] < 0
    assert pl['force'] == (0.0, 0.0, 0.0)
    assert pl['moment'] == (0.0, 0.0, 0.0)


def test_planing_continuous_at_contact():
    loads = [_planing(RC_A - R_A + h, SHARP) for h in (1e-5, 1e-7, 1e-9)]
    depths = [pl['depth'] for pl in loads]
    forces = [np.linalg.norm(pl['force']) for pl in loads]
    assert depths[0] > depths[1] > depths[2] > 0.0
    assert forces[0] > forces[1] > forces[2] > 0.0
    # S12 vanishes linearly: 1 - (D/(D+h))^2 ~ 2h/D, so force / depth tends to a constant
    slopes = [f / d for f, d in zip(forces, depths)]
    assert slopes[2] == pytest.approx(slopes[1], rel=0.05)
    assert forces[2] < 0.1  # N, against ~3 kN at 3 mm


def test_planing_matches_s12_to_s15_by_hand():
    h = 0.003
    delta = RC_A - R_A
    pl = _planing(delta + h, EXACT)
    s_p, m_p, s_pf, m_pf, alpha = _s12_to_s15(h, delta)
    assert pl['depth'] == pytest.approx(h, rel=1e-9)
    assert pl['angle'] == pytest.approx(alpha, rel=1e-12)
    # wall below the body (cavity centre above): the wall pushes up, friction pushes back
    assert_allclose(pl['force'], (-s_pf, 0.0, s_p), rtol=1e-6)
    # moment: r_P->A x force + (m_p + m_pf) n2, with n2 = b1 x e_hat = -b2
    point = np.array([-X_A, 0.0, 0.0])
    pure = np.array(pl['moment']) - np.cross(point, pl['force'])
    assert_allclose(pure, (0.0, -(m_p + m_pf), 0.0), rtol=1e-6, atol=1e-9)


def test_planing_sharp_default_options_match_s12():
    """The sharp model uses the clearance Delta = r_c - r of S12 itself (no 0.2 mm floor)."""
    h = 0.003
    delta = RC_A - R_A  # 5 mm clearance
    pl = _planing(delta + h, SHARP)
    s_p = _s12_to_s15(h, delta)[0]
    # the sharp model's only regularization left is |e| -> sqrt(|e|^2 + (1e-5 m)^2): 6e-9 m on h
    assert pl['normal_force'] == pytest.approx(s_p, rel=1e-5)


def test_planing_smooth_close_to_sharp_away_from_contact():
    # 2 mm clear of the wall (10 switch widths): the smooth model leaks a negligible force
    leak = np.linalg.norm(_planing(0.003, SMOOTH)['force'])
    assert leak < 0.1  # N; the afterbody weighs ~1.5 kN and planing at 3 mm gives ~3 kN
    # 3 mm into the wall (15 widths): the contact switch is fully on in both; what remains is
    # the smooth model's floor of the clearance Delta (+ planing_depth_width = 0.2 mm on 5 mm),
    # a few percent of S12 at most
    f_sharp = np.array(_planing(0.008, SHARP)['force'])
    f_smooth = np.array(_planing(0.008, SMOOTH)['force'])
    assert np.linalg.norm(f_smooth - f_sharp) < 0.03 * np.linalg.norm(f_sharp)
    assert np.linalg.norm(f_sharp) > 1000.0


def test_planing_friction_moment_vanishes_at_contact():
    delta = RC_A - R_A
    point = np.array([-X_A, 0.0, 0.0])
    m_f = []
    for h in (1e-3, 1e-5, 1e-7):
        pl = _planing(delta + h, EXACT)
        pure = -(np.array(pl['moment']) - np.cross(point, pl['force']))[1]
        m_p = _s12_to_s15(h, delta)[1]
        m_f.append(pure - m_p)
        # (the model adds 1 to the friction Reynolds number: 1e-5 relative at h = 1e-5)
        rel = 1e-5 if h >= 1e-5 else 1e-3
        assert m_f[-1] == pytest.approx(_s12_to_s15(h, delta)[3], rel=rel)
    # S15 goes like h^(3/2 - 1/7) (l_p ~ h, bracket ~ sqrt(h), C_dp ~ l_p^(-1/7)): 100x smaller
    # h gives ~500x smaller moment; assert at least h^1.25 (the printed S15 diverges as 1/h)
    assert abs(m_f[1]) < 100.0**-1.25 * abs(m_f[0])
    assert abs(m_f[2]) < 100.0**-1.25 * abs(m_f[1])


def test_planing_no_pull_when_leaving_the_wall():
    # moving away from the wall (upward): sin(alpha_p) floored at 0, no normal force
    pl = _planing(0.008, SHARP, vel=(V, 0.0, +W_DOWN))
    assert pl['normal_force'] == 0.0
    assert pl['angle'] == 0.0
