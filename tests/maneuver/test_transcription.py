"""The pieces of the maneuver transcription: layout, scaling, collocation, end trims, path grid."""

import casadi as ca
import numpy as np
import pytest

from scmdao.dynamics.limits import ControlLimits
from scmdao.dynamics.states import (
    CONTROL_INDEX,
    CONTROL_NAMES,
    N_CONTROLS,
    N_STATES,
    STATE_INDEX,
    STATE_NAMES,
)
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import make_design
from scmdao.maneuver.activity import BOUND_LIMITS
from scmdao.maneuver.bounds import decision_bounds, state_limits
from scmdao.maneuver.collocation import interval_function
from scmdao.maneuver.end_trims import (
    END_FIXED,
    END_TRIM_RESIDUALS,
    START_FIXED,
    TRIM_STATES,
    fix_end_states,
    trim_controls,
    trim_rows,
    trim_states,
)
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS, ManeuverLimits
from scmdao.maneuver.mesh import GRID_CLUSTERING, interval_fractions, node_fractions
from scmdao.maneuver.path_grid import path_points, path_times
from scmdao.maneuver.scaling import (
    CONTROL_SCALE,
    RESIDUAL_SCALE,
    STATE_SCALE,
    TIME_SCALE,
    TRIM_RESIDUAL_SCALE,
    U_SCALE,
    Y_SCALE,
    DecisionLayout,
)
from scmdao.maneuver.solver_options import COLD_START_MAX_ITER, solver_options
from scmdao.maneuver.transcription import PARAMETER_NAMES, ManeuverNLP
from scmdao.trim.residuals import TRIM_RESIDUALS, TRIM_UNKNOWNS
from scmdao.trim.solve import trim

N = 5


def _random_blocks(rng, n=N):
    return (
        rng.normal(size=(N_STATES, n + 1)) * Y_SCALE[:, None],
        rng.normal(size=(N_CONTROLS, n)) * U_SCALE[:, None],
        rng.normal(size=N_CONTROLS) * U_SCALE,
        rng.normal(size=N_CONTROLS) * U_SCALE,
        abs(rng.normal()) * TIME_SCALE,
    )


def test_named_maps_follow_the_vector_order():
    assert tuple(STATE_INDEX) == STATE_NAMES and tuple(CONTROL_INDEX) == CONTROL_NAMES
    assert [STATE_INDEX[k] for k in STATE_NAMES] == list(range(N_STATES))
    assert [CONTROL_INDEX[k] for k in CONTROL_NAMES] == list(range(N_CONTROLS))
    # one scale per quantity, under the names of the vectors they scale
    assert tuple(STATE_SCALE) == STATE_NAMES and tuple(RESIDUAL_SCALE) == STATE_NAMES
    assert tuple(CONTROL_SCALE) == CONTROL_NAMES
    assert tuple(TRIM_RESIDUAL_SCALE) == tuple(TRIM_RESIDUALS)
    assert np.array_equal(Y_SCALE, [STATE_SCALE[k] for k in STATE_NAMES])
    assert np.array_equal(U_SCALE, [CONTROL_SCALE[k] for k in CONTROL_NAMES])
    # the trim fixes every state but the position, in state order
    assert TRIM_STATES == STATE_NAMES[3:]
    assert END_TRIM_RESIDUALS == tuple(TRIM_RESIDUALS)[:12]


def test_layout_blocks_tile_the_decision_vector():
    lay = DecisionLayout(N)
    blocks = [lay.states, lay.controls, lay.start_controls, lay.end_controls]
    assert blocks[0].start == 0
    for a, b in zip(blocks, blocks[1:]):
        assert a.stop == b.start
    assert lay.time == blocks[-1].stop == lay.size - 1
    assert lay.size == N_STATES * (N + 1) + N_CONTROLS * N + 2 * N_CONTROLS + 1


def test_pack_unpack_round_trip(rng):
    lay = DecisionLayout(N)
    blocks = _random_blocks(rng)
    x = lay.pack(*blocks)
    d = lay.unpack(x)
    for got, want in zip((d.states, d.controls, d.start_controls, d.end_controls, d.time), blocks):
        assert np.allclose(got, want, rtol=1e-15, atol=0.0)
    assert np.allclose(lay.pack(*vars(d).values()), x, rtol=1e-15, atol=0.0)
    # each entry is its physical value over its scale
    assert x[lay.time] * TIME_SCALE == pytest.approx(blocks[4], rel=1e-15)
    k = STATE_INDEX['u']
    assert np.allclose(x[lay.state_entries('u')] * STATE_SCALE['u'], blocks[0][k], rtol=1e-15)


def test_symbolic_unpack_matches_numeric(rng):
    lay = DecisionLayout(N)
    x = lay.pack(*_random_blocks(rng))
    xs = ca.SX.sym('x', lay.size)
    d = lay.unpack(xs)
    f = ca.Function(
        'unpack', [xs], [d.states, d.controls, d.start_controls, d.end_controls, d.time]
    )
    ref = lay.unpack(x)
    for got, want in zip(
        f(x), (ref.states, ref.controls, ref.start_controls, ref.end_controls, ref.time)
    ):
        assert np.array_equal(np.asarray(got).reshape(np.shape(want)), want)


def test_named_entries_point_at_their_quantities():
    lay = DecisionLayout(N)
    y, u = np.zeros((N_STATES, N + 1)), np.zeros((N_CONTROLS, N))
    y[STATE_INDEX['q']] = 1.0
    x = lay.pack(y, u, np.zeros(N_CONTROLS), np.zeros(N_CONTROLS), 0.0)
    assert np.array_equal(np.flatnonzero(x), lay.state_entries('q'))
    k = CONTROL_INDEX['fin_angle_2']
    u[k], u0, u1 = 1.0, np.eye(N_CONTROLS)[k], np.eye(N_CONTROLS)[k]
    x = lay.pack(np.zeros_like(y), u, u0, u1, 0.0)
    entries = lay.control_entries('fin_angle_2')
    assert np.array_equal(np.flatnonzero(x), np.sort(entries))
    assert entries[-2] in range(lay.start_controls.start, lay.start_controls.stop)
    assert entries[-1] in range(lay.end_controls.start, lay.end_controls.stop)


def test_scaled_states_is_a_view(rng):
    lay = DecisionLayout(N)
    x = lay.pack(*_random_blocks(rng))
    lay.scaled_states(x)[STATE_INDEX['v'], 2] = 7.0
    assert lay.unpack(x).states[STATE_INDEX['v'], 2] == 7.0 * STATE_SCALE['v']


def test_trim_unknowns_split_by_name():
    z = np.arange(len(TRIM_UNKNOWNS), dtype=float)
    s = trim_states(z)
    assert s['roll'] == 0.0 and s['q'] == 7.0 and s['r'] == 8.0
    assert np.array_equal(trim_controls(z), np.arange(9.0, 15.0))


def test_bounds_fix_the_end_states_and_scale_the_limits():
    lay = DecisionLayout(N)
    lim = ManeuverLimits(controls=ControlLimits(thrust_max=2e4), max_roll_rate=2.5)
    lbx, ubx = decision_bounds(lay, lim)
    d_lo, d_hi = lay.unpack(lbx), lay.unpack(ubx)
    for k in START_FIXED:
        assert d_lo.states[STATE_INDEX[k], 0] == d_hi.states[STATE_INDEX[k], 0] == 0.0
    for k in END_FIXED:
        assert d_lo.states[STATE_INDEX[k], -1] == d_hi.states[STATE_INDEX[k], -1] == 0.0
    p = STATE_INDEX['p']
    assert np.allclose(d_hi.states[p], 2.5) and np.allclose(d_lo.states[p], -2.5)
    assert np.all(np.isinf(d_hi.states[STATE_INDEX['x'], 1:]))
    assert d_lo.states[STATE_INDEX['u'], 1] == 1.0
    thrust = lay.control_entries('thrust')
    assert np.allclose(ubx[thrust] * CONTROL_SCALE['thrust'], 2e4) and np.all(lbx[thrust] == 0)
    assert d_lo.time == pytest.approx(lim.min_time) and d_hi.time == pytest.approx(lim.max_time)
    assert set(state_limits(lim)) <= set(STATE_NAMES)
    lo, hi = np.ones((N_STATES, 3)), np.ones((N_STATES, 3))
    fix_end_states(lo, hi)
    assert lo.sum() == hi.sum() == 3 * N_STATES - len(START_FIXED) - len(END_FIXED)


def test_bound_limits_name_documented_limits():
    for name, (kind, names, _) in BOUND_LIMITS.items():
        owner = DEFAULT_MANEUVER_LIMITS.controls if kind == 'control' else DEFAULT_MANEUVER_LIMITS
        assert hasattr(owner, name)
        assert set(names) <= set(CONTROL_NAMES if kind == 'control' else STATE_NAMES)


def test_path_grid_points_and_times():
    y = np.arange(float(N_STATES * (N + 1))).reshape((N_STATES, N + 1))
    nodes = node_fractions(N)
    pts = path_points(y, at_nodes=True)
    t = path_times(nodes, 3.0, at_nodes=True)
    assert len(pts) == len(t) == 2 * N + 1
    assert np.array_equal(pts[1], (y[:, 0] + y[:, 1]) / 2) and np.array_equal(pts[2], y[:, 1])
    assert t[0] == 0.0 and t[-1] == 3.0
    assert t[1] == pytest.approx(1.5 * nodes[1]) and t[2] == pytest.approx(3.0 * nodes[1])
    pts = path_points(y, at_nodes=False)
    t = path_times(nodes, 3.0, at_nodes=False)
    assert len(pts) == len(t) == N + 2
    assert np.array_equal(pts[-1], y[:, N]) and t[1] == pytest.approx(1.5 * nodes[1])
    # on a uniform grid the midpoints fall half an interval in
    assert path_times(node_fractions(N, 0.0), 3.0, at_nodes=False)[1] == pytest.approx(1.5 / N)


def test_graded_grid_lengths_follow_the_map():
    """The intervals are (1 - a) / N at the ends and (1 + a) / N in the middle, summing to 1."""
    a = GRID_CLUSTERING
    for n in (8, 40, 80):
        h = interval_fractions(n)
        assert h.sum() == pytest.approx(1.0, abs=1e-15) and np.all(h > 0)
        # the exact interval length is the integral of ds/dxi over it: 1/n - a/n sinc-like terms
        xi = np.arange(n + 1) / n
        exact = np.diff(xi - a * np.sin(2 * np.pi * xi) / (2 * np.pi))
        assert np.allclose(h, exact, rtol=0, atol=1e-15)
        assert h[0] == pytest.approx(h[-1]) and h[0] < h[n // 2]
    # the fine limit: ends (1 - a) / N, middle (1 + a) / N
    h = interval_fractions(1000)
    assert h[0] * 1000 == pytest.approx(1 - a, rel=1e-4)
    assert h[500] * 1000 == pytest.approx(1 + a, rel=1e-4)
    # doubling N halves the intervals of the same map: every other node of 2N is a node of N
    assert np.allclose(node_fractions(80)[::2], node_fractions(40), atol=1e-15)
    assert np.array_equal(node_fractions(10, 0.0), np.arange(11) / 10)
    with pytest.raises(ValueError, match='clustering'):
        node_fractions(10, 1.0)


def test_solver_options():
    cold, warm = solver_options(500, 60, {'max_cpu_time': 5.0})
    assert cold['ipopt.max_iter'] == COLD_START_MAX_ITER and warm['ipopt.max_iter'] == 500
    assert warm['ipopt.warm_start_init_point'] == 'yes'
    assert 'ipopt.warm_start_init_point' not in cold
    assert cold['ipopt.max_cpu_time'] == warm['ipopt.max_cpu_time'] == 5.0
    assert cold['calc_lam_p'] and warm['calc_lam_p']


@pytest.fixture(scope='module')
def level():
    """A level trim of the nominal design, as (design, trim unknowns)."""
    d = make_design({})
    return d, trim(d).vector


def test_a_level_trim_is_a_steady_solution_of_the_collocation_and_the_end_trims(level):
    # a level trim moves along i1 at V with every other state constant: on an interval of
    # length h it advances the position by V h, and both rules give zero residual there
    d, z = level
    p = ca.SX.sym('p', len(PARAMETER_NAMES))
    sym = Vehicle({k: p[i] for i, k in enumerate(PARAMETER_NAMES[:-1])})
    p_num = [d.as_dict()[k] for k in PARAMETER_NAMES[:-1]] + [0.0]
    ya = np.zeros(N_STATES)
    for k, v in trim_states(z).items():
        ya[STATE_INDEX[k]] = v
    h = 0.05
    yb = ya.copy()
    yb[STATE_INDEX['x']] += d.speed * h
    u = trim_controls(z)
    for scheme in ('midpoint', 'euler'):
        res = np.asarray(interval_function(sym, p, scheme)(ya, yb, u, h, p_num)).ravel()
        assert np.abs(res).max() < 1e-8, scheme
    # a step that is not the trim's leaves a residual in the position kinematics
    yb[STATE_INDEX['y']] += 1.0
    res = np.asarray(interval_function(sym, p, 'midpoint')(ya, yb, u, h, p_num)).ravel()
    assert res[STATE_INDEX['y']] == pytest.approx(1.0 / h / RESIDUAL_SCALE['y'], rel=1e-6)
    # the end-trim rows of that state and its controls vanish; of another heading, they do not
    ys, us = ca.SX.sym('y', N_STATES), ca.SX.sym('u', N_CONTROLS)
    f = ca.Function(
        'trim', [ys, us, p], [trim_rows(sym, p[PARAMETER_NAMES.index('speed')], ys, us, 0.0)]
    )
    assert np.abs(np.asarray(f(ya, u, p_num))).max() < 1e-8
    assert f(ya, u, p_num).shape[0] == len(END_TRIM_RESIDUALS)
    turned = ya.copy()
    turned[STATE_INDEX['yaw']] = 0.3
    assert np.abs(np.asarray(f(turned, u, p_num))).max() > 1.0


def test_nlp_rows_tile_g_and_the_guess_is_packed_by_name(level):
    d, z = level
    nlp = ManeuverNLP(4)
    starts = [r.start for r in nlp.rows.values()]
    stops = [r.stop for r in nlp.rows.values()]
    assert starts[0] == 0 and starts[1:] == stops[:-1] and stops[-1] == nlp.n_constraints
    assert nlp.rows['collocation'].stop == N_STATES * 4
    assert nlp.rows['path'].stop - nlp.rows['path'].start == len(nlp.path) * (2 * 4 + 1)
    outside = np.ones(nlp.n_constraints, bool)
    outside[nlp._g_path] = False
    assert not nlp._lbg[outside].any() and not nlp._ubg[outside].any()
    assert nlp.n_variables == nlp.layout.size == nlp._lbx.size
    g = nlp.initial_guess(z, z, d.speed, 0.5, time_guess=2.0)
    x = nlp.layout.unpack(g)
    assert x.time == pytest.approx(2.0)
    assert x.states[STATE_INDEX['yaw'], -1] == pytest.approx(0.5)
    # the guess turns at a steady rate in time, on the graded nodes
    assert np.array_equal(nlp.nodes, node_fractions(4))
    assert np.allclose(x.states[STATE_INDEX['yaw']], 0.5 * nlp.nodes)
    assert x.states[STATE_INDEX['u'], 0] == pytest.approx(trim_states(z)['u'])
    assert np.allclose(x.start_controls, trim_controls(z))
