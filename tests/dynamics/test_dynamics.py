"""Loads symmetry, 6-DOF equations of motion, kinematics and trim (SPEC sections 2 and 6)."""

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

import scmdao.dynamics.eom as eom
from scmdao.dynamics.kinematics import euler_rates, rotation_matrix
from scmdao.dynamics.loads import loads
from scmdao.dynamics.states import N_STATES, STATE_INDEX
from scmdao.dynamics.vehicle import ModelOptions, vehicle_from_design
from scmdao.geometry.mass import mass_properties
from scmdao.trim.solve import trim

G = 9.81
V = 78.0
SHARP = ModelOptions(smooth=False)


@pytest.fixture(scope='module')
def vehicle():
    return vehicle_from_design()


def _rot(roll, pitch, yaw):
    return np.array(rotation_matrix(roll, pitch, yaw), dtype=float)


def _hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _state(**kw):
    y = np.zeros(N_STATES)
    y[STATE_INDEX['u']] = V
    for k, v in kw.items():
        y[STATE_INDEX[k]] = v
    return y


# ----------------------------------------------------------------------------------------------
# symmetry of the loads
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize('opts', [None, SHARP], ids=['smooth', 'sharp'])
@pytest.mark.parametrize('w, q, pitch', [(0.3, 0.0, 0.0), (-0.8, 0.05, 0.02), (1.5, -0.1, -0.03)])
def test_symmetric_flight_has_no_lateral_loads(opts, w, q, pitch):
    veh = vehicle_from_design() if opts is None else vehicle_from_design(opts=opts)
    y = _state(w=w, q=q, pitch=pitch)
    u = [18000.0, 0.04, 0.0, 0.012, 0.0, -0.012]
    ld = loads(veh, list(y), u)
    f, m = np.array(ld['force'], float), np.array(ld['moment'], float)
    assert abs(f[1]) <= 1e-9 * np.linalg.norm(f)
    assert abs(m[0]) <= 1e-9 * np.linalg.norm(m)
    assert abs(m[2]) <= 1e-9 * np.linalg.norm(m)
    # and the test is not empty: pitch-plane loads are there (near balance, so |f| is modest)
    assert np.linalg.norm(f) > 100.0 and abs(m[1]) > 1.0
    assert abs(ld['forces']['fin_2'][2]) > 100.0
    # fins 2 and 4 see the same cavity
    assert ld['fin_wetted_span'][1] == pytest.approx(ld['fin_wetted_span'][3], rel=1e-14)


@pytest.mark.parametrize('opts', [None, SHARP], ids=['smooth', 'sharp'])
def test_mirror_symmetry_of_loads(rng, opts):
    """Reflecting the flight in the b1-b3 plane reflects the loads: (F1,-F2,F3), (-M1,M2,-M3)."""
    veh = vehicle_from_design() if opts is None else vehicle_from_design(opts=opts)
    for _ in range(5):
        y = _state(
            roll=rng.normal(0, 0.3),
            pitch=rng.normal(0, 0.05),
            yaw=rng.normal(0, 1.0),
            v=rng.normal(0, 0.8),
            w=rng.normal(0, 0.8),
            p=rng.normal(0, 0.5),
            q=rng.normal(0, 0.1),
            r=rng.normal(0, 0.1),
        )
        u = np.concatenate([[17000.0, rng.normal(0, 0.05)], rng.normal(0, 0.02, 4)])
        ym = y * np.array([1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1])
        # fin 2 <-> fin 4 and every deflection changes sign (a reflection flips handedness)
        um = np.array([u[0], u[1], -u[2], -u[5], -u[4], -u[3]])
        a = loads(veh, list(y), list(u))
        b = loads(veh, list(ym), list(um))
        fa, ma = np.array(a['force'], float), np.array(a['moment'], float)
        fb, mb = np.array(b['force'], float), np.array(b['moment'], float)
        assert_allclose(fb, fa * [1, -1, 1], rtol=1e-10, atol=1e-9 * np.linalg.norm(fa))
        assert_allclose(mb, ma * [-1, 1, -1], rtol=1e-10, atol=1e-9 * np.linalg.norm(ma))


# ----------------------------------------------------------------------------------------------
# kinematics
# ----------------------------------------------------------------------------------------------


def test_rotation_matrix_orthonormal(rng):
    for _ in range(10):
        r = _rot(*rng.uniform(-1.4, 1.4, 3))
        assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)


def test_rotation_matrix_conventions():
    # pitch positive nose up: the body axis b1 gets a positive i3 (up) component
    for pitch in (0.01, 0.3, 1.2):
        assert (_rot(0.0, pitch, 0.0) @ [1, 0, 0])[2] == pytest.approx(np.sin(pitch), rel=1e-14)
    # yaw positive to port: b1 swings toward +i2
    assert (_rot(0.0, 0.0, 0.2) @ [1, 0, 0])[1] == pytest.approx(np.sin(0.2), rel=1e-14)
    # roll positive starboard side down: the starboard axis -b2 gets a negative i3 component
    assert (_rot(0.2, 0.0, 0.0) @ [0, -1, 0])[2] == pytest.approx(-np.sin(0.2), rel=1e-14)


def _angles(t):
    return np.array([0.3 * np.sin(1.3 * t) + 0.1, 0.5 * np.cos(0.7 * t), 1.1 * t - 0.4])


def _angle_rates(t):
    return np.array([0.39 * np.cos(1.3 * t), -0.35 * np.sin(0.7 * t), 1.1])


@pytest.mark.parametrize('t', [0.0, 0.7, 1.9, 3.3])
def test_euler_rates_consistent_with_rotation_matrix(t):
    """Along a trajectory of Euler angles, w = vee(R^T R') by finite differences; then
    euler_rates(roll, pitch, w) must return the known angle rates."""
    dt = 1e-6
    r = _rot(*_angles(t))
    rdot = (_rot(*_angles(t + dt)) - _rot(*_angles(t - dt))) / (2 * dt)
    omega_hat = r.T @ rdot
    assert_allclose(omega_hat, -omega_hat.T, atol=1e-8)
    w = np.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
    ang = _angles(t)
    rates = np.array(euler_rates(ang[0], ang[1], tuple(w)), float)
    assert_allclose(rates, _angle_rates(t), rtol=1e-7, atol=1e-8)


# ----------------------------------------------------------------------------------------------
# equations of motion
# ----------------------------------------------------------------------------------------------

Y_TEST = np.array([1.0, -2.0, 0.3, 0.1, 0.02, 0.3, 78.0, 0.5, 1.0, 0.2, 0.05, -0.03])
U_TEST = np.array([18000.0, 0.04, 0.01, 0.012, -0.005, -0.01])


@pytest.mark.parametrize('opts', [None, SHARP], ids=['smooth', 'sharp'])
def test_implicit_vanishes_on_explicit(opts):
    veh = vehicle_from_design() if opts is None else vehicle_from_design(opts=opts)
    yd = eom.explicit(veh, list(Y_TEST), list(U_TEST))
    res = np.array(eom.implicit(veh, yd, list(Y_TEST), list(U_TEST)), float)
    scale = np.array([V] * 3 + [1.0] * 3 + [2e4] * 3 + [2e4 * 4] * 3)
    assert_allclose(res / scale, 0.0, atol=1e-12)
    # and it does not vanish on a wrong derivative
    yd_wrong = np.array(yd, float)
    yd_wrong[10] += 1.0
    res = np.array(eom.implicit(veh, list(yd_wrong), list(Y_TEST), list(U_TEST)), float)
    assert np.max(np.abs(res[6:])) > 1.0


def _fake_loads(force_fn):
    def fake(vehicle, state, control):
        f, m = force_fn(vehicle, state)
        return {'force': tuple(f), 'moment': tuple(m)}

    return fake


def test_newton_euler_force_at_nose(monkeypatch, vehicle):
    """A transverse force F b3 at the nose P of a body at rest: the mass centre accelerates at
    F/m and the body turns about b2 at -F x_cm / J_cm (r_cm->P = x_cm b1); P accelerates at
    F/m + x_cm^2 F / J_cm."""
    mp = mass_properties()
    force = 1000.0
    monkeypatch.setattr(eom, 'loads', _fake_loads(lambda v, y: ((0, 0, force), (0, 0, 0))))
    y = np.zeros(N_STATES)
    yd = eom.state_derivative(vehicle, y, np.zeros(6))
    j_cm = mp.inertia_transverse - mp.mass * mp.x_cm**2
    qdot = -force * mp.x_cm / j_cm
    assert yd[10] == pytest.approx(qdot, rel=1e-12)
    assert yd[9] == 0.0 and yd[11] == 0.0
    assert yd[8] == pytest.approx(force / mp.mass + mp.x_cm**2 * force / j_cm, rel=1e-12)
    assert yd[6] == 0.0 and yd[7] == 0.0


def test_gravity_alone_is_free_fall(monkeypatch, vehicle):
    """Gravity at the mass centre of a body at rest, pitched and rolled: P falls at g, no spin."""
    mp = mass_properties()

    def grav(v, y):
        up = _rot(y[3], y[4], y[5])[2]
        f = -mp.mass * G * up
        return f, np.cross([-mp.x_cm, 0.0, 0.0], f)

    monkeypatch.setattr(eom, 'loads', _fake_loads(grav))
    y = np.zeros(N_STATES)
    y[3:6] = (0.3, -0.2, 1.0)
    yd = eom.state_derivative(vehicle, y, np.zeros(6))
    assert_allclose(yd[9:], 0.0, atol=1e-12)
    acc_earth = _rot(*y[3:6]) @ yd[6:9]
    assert_allclose(acc_earth, (0.0, 0.0, -G), atol=1e-12)


def test_torque_free_motion_conserves_momentum_and_energy(monkeypatch, vehicle):
    """No loads: linear momentum and angular momentum about the earth origin (earth axes) and
    kinetic energy are constant along a spinning, translating trajectory."""
    monkeypatch.setattr(eom, 'loads', _fake_loads(lambda v, y: ((0, 0, 0), (0, 0, 0))))
    mp = mass_properties()
    m, r_cm = mp.mass, np.array([-mp.x_cm, 0.0, 0.0])
    j_cm = mp.inertia_cm

    def invariants(y):
        rot = _rot(*y[3:6])
        v, w = y[6:9], y[9:12]
        # about the mass centre: l = m v_cm, h_O = r_cm x l + J_cm w (earth axes)
        v_cm = rot @ (v + np.cross(w, r_cm))
        p_cm = y[0:3] + rot @ r_cm
        lin = m * v_cm
        ang = np.cross(p_cm, lin) + rot @ (j_cm @ w)
        energy = 0.5 * m * v_cm @ v_cm + 0.5 * w @ j_cm @ w
        # SPEC S1 form about the nose P: l^E = R l^B, h_O = R h_P + r_P x l^E
        lin_p = rot @ (m * v + mp.first_moment.T @ w)
        ang_p = rot @ (mp.first_moment @ v + mp.inertia @ w) + np.cross(y[0:3], lin_p)
        return lin, ang, energy, lin_p, ang_p

    y0 = np.array([0.0, 0.0, 0.0, 0.1, 0.2, -0.3, 10.0, 1.0, -2.0, 4.0, 0.3, -0.2])
    u0 = np.zeros(6)
    sol = solve_ivp(
        lambda t, y: eom.state_derivative(vehicle, y, u0),
        (0.0, 3.0),
        y0,
        method='DOP853',
        rtol=1e-10,
        atol=1e-12,
    )
    assert sol.success
    assert np.max(np.abs(sol.y[4])) < 1.3  # away from the Euler singularity
    lin0, ang0, e0, _, _ = invariants(y0)
    # the motion is not trivial: the nose velocity direction and the attitude change
    assert np.max(np.abs(sol.y[5] - y0[5])) > 0.05
    assert np.max(np.abs(sol.y[10:12] - y0[10:12, None])) > 0.05
    for y in sol.y.T[:: max(1, sol.y.shape[1] // 20)]:
        lin, ang, e, lin_p, ang_p = invariants(y)
        for a, b in ((lin, lin0), (ang, ang0), (lin_p, lin0), (ang_p, ang0)):
            assert_allclose(a, b, rtol=0, atol=1e-8 * np.linalg.norm(b))
        assert e == pytest.approx(e0, rel=1e-8)


def test_momentum_in_nose_form_matches_mass_centre_form(vehicle):
    """h_O = R h_P + r_P x l (SPEC S1 with S_P and J_P) equals r_cm x m v_cm + R J_cm w."""
    mp = mass_properties()
    y = Y_TEST
    rot = _rot(*y[3:6])
    v, w = y[6:9], y[9:12]
    l_b = mp.mass * v + mp.first_moment.T @ w
    h_b = mp.first_moment @ v + mp.inertia @ w
    h_o = rot @ h_b + np.cross(y[0:3], rot @ l_b)
    r_cm = np.array([-mp.x_cm, 0.0, 0.0])
    v_cm = rot @ (v + np.cross(w, r_cm))
    h_ref = np.cross(y[0:3] + rot @ r_cm, mp.mass * v_cm) + rot @ (mp.inertia_cm @ w)
    assert_allclose(rot @ l_b, mp.mass * v_cm, rtol=1e-13)
    assert_allclose(h_o, h_ref, rtol=1e-11)


@pytest.mark.parametrize('opts', [None, SHARP], ids=['smooth', 'sharp'])
def test_casadi_jacobian_matches_finite_differences(opts):
    veh = vehicle_from_design() if opts is None else vehicle_from_design(opts=opts)
    _, f_exp = eom.casadi_functions(veh)
    y, u = ca.SX.sym('y', N_STATES), ca.SX.sym('u', 6)
    z = ca.vertcat(y, u)
    jac = ca.Function('eom_jacobian', [y, u], [ca.jacobian(f_exp(y, u), z)])
    j_ad = np.array(jac(Y_TEST, U_TEST))
    # a state with every load active: planing contact and partly wetted fins
    ld = loads(veh, list(Y_TEST), list(U_TEST))
    assert 0.0 < ld['planing_depth'] < 0.03
    assert min(ld['fin_wetted_span']) > 0.0 and min(ld['fin_wetted_span']) < 0.19
    x0 = np.concatenate([Y_TEST, U_TEST])
    # the CasADi function evaluates the same model as numpy
    assert_allclose(
        np.array(f_exp(Y_TEST, U_TEST)).ravel(),
        eom.state_derivative(veh, Y_TEST, U_TEST),
        rtol=1e-12,
        atol=1e-12,
    )
    j_fd = np.zeros_like(j_ad)
    for k in range(x0.size):
        h = 1e-6 * max(1.0, abs(x0[k]))
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        fp = eom.state_derivative(veh, xp[:N_STATES], xp[N_STATES:])
        fm = eom.state_derivative(veh, xm[:N_STATES], xm[N_STATES:])
        j_fd[:, k] = (fp - fm) / (2 * h)
    scale = np.max(np.abs(j_ad), axis=1, keepdims=True)
    assert np.all(scale > 0)
    assert_allclose(j_ad / scale, j_fd / scale, rtol=0, atol=1e-5)


# ----------------------------------------------------------------------------------------------
# trim
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope='module')
def level_trim():
    return trim(None)


@pytest.fixture(scope='module')
def turn_trim():
    return trim(None, load_factor=2.0)


def _trim_state(res):
    u = res.unknowns
    y = np.zeros(N_STATES)
    for k in ('roll', 'pitch', 'yaw', 'u', 'v', 'w', 'p', 'q', 'r'):
        y[STATE_INDEX[k]] = u[k]
    return y, np.array([u['thrust'], u['cavitator_angle'], *res.fin_angles])


def test_level_trim(level_trim, vehicle):
    res = level_trim
    assert res.success
    assert res.residual_norm < 1e-8
    f1, f2, f3, f4 = res.fin_angles
    assert abs(f1) < 1e-6 and abs(f3) < 1e-6
    assert f2 == pytest.approx(-f4, abs=1e-8)
    assert abs(f2) > 1e-4  # the fin pair does carry lift
    assert res.thrust == pytest.approx(18317.6, rel=0.01)
    # independent checks on the trim state: steady (no accelerations) and flying at (V, 0, 0)
    y, u = _trim_state(res)
    yd = eom.state_derivative(vehicle, y, u)
    assert_allclose(yd[6:9], 0.0, atol=1e-9)
    assert_allclose(yd[9:12], 0.0, atol=1e-9)
    assert_allclose(yd[0:3], (V, 0.0, 0.0), atol=1e-9)
    assert_allclose(yd[3:6], 0.0, atol=1e-10)
    # range S21 with a_0 = 1000 m/s: D = a_0 V m / delta_T, the reference's 638.7 m within 1%
    assert 1000.0 * V * 150.0 / res.thrust == pytest.approx(638.7, rel=0.01)


def test_level_turn_trim(turn_trim, vehicle):
    res = turn_trim
    n = 2.0
    assert res.success
    assert res.residual_norm < 1e-8
    omega = G / V * np.sqrt(n**2 - 1)
    assert res.turn_rate == pytest.approx(omega, rel=1e-12)
    # a level turn to port (yaw positive to port) banks port side down: roll = -arccos(1/n)
    assert res.unknowns['roll'] == pytest.approx(-np.arccos(1 / n), abs=np.deg2rad(2.0))
    y, u = _trim_state(res)
    rot = _rot(*y[3:6])
    assert_allclose(rot @ y[6:9], (V, 0.0, 0.0), atol=1e-8)
    assert_allclose(rot @ y[9:12], (0.0, 0.0, omega), atol=1e-10)
    yd = eom.state_derivative(vehicle, y, u)
    assert_allclose(yd[6:12], 0.0, atol=1e-8)
    # Euler rates of the trim: only the heading turns, at Omega
    assert_allclose(yd[3:6], (0.0, 0.0, omega), atol=1e-10)
    # load factor: the non-gravity force turns the mass centre on its circle and holds the
    # weight, F = m (Omega i3 x v_cm + g i3), of magnitude ~ n m g
    mp = mass_properties()
    ld = loads(vehicle, list(y), list(u))
    f_ng = rot @ (np.array(ld['force'], float) - np.array(ld['forces']['gravity'], float))
    v_cm = rot @ (y[6:9] + np.cross(y[9:12], [-mp.x_cm, 0.0, 0.0]))
    expected = mp.mass * (np.cross([0.0, 0.0, omega], v_cm) + [0.0, 0.0, G])
    assert_allclose(f_ng, expected, atol=1e-6 * mp.mass * G)
    assert np.linalg.norm(f_ng) == pytest.approx(n * mp.mass * G, rel=0.01)
