"""RandomRestartDriver on small analytic problems with disconnected feasible regions."""

import numpy as np
import openmdao.api as om
import pytest

from scmdao.core.parallel import setup_problem
from scmdao.drivers.random_restart import RandomRestartDriver


class Islands(om.ExplicitComponent):
    """
    f = (x - 2.2)^2 + (y - 1)^2 with the operational constraint g = cos(2 pi x) >= 0.8.

    The feasible set is the union of the strips |x - k| <= 0.1024 (k integer): disconnected.
    The unconstrained optimum (2.2, 1) is infeasible; the best feasible point is x = 2.1024 on
    the strip around 2, f = 0.0095, while the strip around 3 gives at best f = 0.475. The model
    fails (AnalysisError) for x > 3.95 and in 2.27 < x < 2.33, next to the unconstrained optimum.
    """

    def setup(self):
        self.add_input('x', 3.6)
        self.add_input('y', 0.0)
        self.add_output('f')
        self.add_output('g')
        self.add_output('h')
        self.declare_partials('*', '*')

    def compute(self, i, o):
        x = i['x'][0]
        if x > 3.95 or 2.27 < x < 2.33:
            raise om.AnalysisError(f'x = {x} is in a failure zone')
        o['f'] = (i['x'] - 2.2) ** 2 + (i['y'] - 1.0) ** 2
        o['g'] = np.cos(2 * np.pi * i['x'])
        o['h'] = i['x'] + i['y']

    def compute_partials(self, i, J):
        J['f', 'x'] = 2 * (i['x'] - 2.2)
        J['f', 'y'] = 2 * (i['y'] - 1.0)
        J['g', 'x'] = -2 * np.pi * np.sin(2 * np.pi * i['x'])
        J['g', 'y'] = 0.0
        J['h', 'x'] = 1.0
        J['h', 'y'] = 1.0


def build(driver, path, x0=3.6, expensive=None):
    """The islands problem; with ``expensive``, that component's t <= 0.3 as well."""
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', Islands(), promotes=['*'])
    if expensive is not None:
        p.model.add_subsystem('e', expensive, promotes=['*'])
    p.model.add_design_var('x', lower=0.0, upper=4.0)
    p.model.add_design_var('y', lower=-1.0, upper=2.0)
    p.model.add_objective('f')
    p.model.add_constraint('g', lower=0.8)
    p.model.add_constraint('h', upper=10.0)
    if expensive is not None:
        p.model.add_constraint('t', upper=0.3)
    p.driver = driver
    p.driver.add_recorder(om.SqliteRecorder(str(path)))
    setup_problem(p)
    p.set_val('x', x0)
    return p


def rr(**kw):
    opts = dict(
        optimizer='SLSQP', tol=1e-10, disp=False, radius=0.15, seed=3, operational_constraints=['g']
    )
    opts.update(kw)
    return RandomRestartDriver(**opts)


BEST_X = 2.0 + np.arccos(0.8) / (2 * np.pi)  # 2.1024, on the strip around 2


def test_plain_slsqp_fails_from_the_same_start_the_driver_succeeds_from(tmp_path):
    plain = build(
        om.ScipyOptimizeDriver(optimizer='SLSQP', tol=1e-10, disp=False),
        tmp_path / 'plain.sql',
        x0=3.6,
    )
    with pytest.raises(om.AnalysisError):
        plain.run_driver()
    d = rr()
    p = build(d, tmp_path / 'rr.sql', x0=3.6)
    assert p.run_driver().success
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    assert p.get_val('g')[0] >= 0.8 - 1e-9
    assert set(d.stage_summary) >= {'unconstrained', 'check', 'search', 'restricted'}
    assert d.stage_summary['check']['max_violation'] > 0.1  # the first optimum is infeasible


def test_plain_slsqp_ends_on_the_worse_island_the_driver_finds_the_better(tmp_path):
    plain = build(
        om.ScipyOptimizeDriver(optimizer='SLSQP', tol=1e-10, disp=False),
        tmp_path / 'plain.sql',
        x0=2.95,
    )
    plain.run_driver()
    assert plain.get_val('x')[0] == pytest.approx(3.0 - (BEST_X - 2.0), abs=1e-6)  # 2.8976
    p = build(rr(), tmp_path / 'rr.sql', x0=2.95)
    p.run_driver()
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    # f = 0.0095 against 0.4866 on the strip around 3
    assert p.get_val('f')[0] == pytest.approx((BEST_X - 2.2) ** 2, abs=1e-8)
    assert p.get_val('f')[0] < 0.05 * plain.get_val('f')[0]


def test_failures_are_recorded_as_failed_and_counted(tmp_path):
    # a ball around the unconstrained optimum (2.2, 1) that covers the failure zone 2.27..2.33
    d = rr(radius=0.1, seed=0, max_samples=200)
    p = build(d, tmp_path / 'rr.sql')
    p.run_driver()
    cr = om.CaseReader(str(tmp_path / 'rr.sql'))
    cases = [cr.get_case(c) for c in cr.list_cases('driver', out_stream=None)]
    failed = [c for c in cases if not c.success]
    n_fail = sum(row.get('failures', 0) for row in d.stage_summary.values())
    assert n_fail > 0 and len(failed) == n_fail
    assert all('failure zone' in c.msg for c in failed)
    names = [c.name for c in cases]
    assert len(names) == len(set(names))  # no recorded case is overwritten
    assert any(n.startswith('search') for n in names)


def test_same_seed_same_cases(tmp_path):
    runs = []
    for k in range(2):
        p = build(rr(seed=11), tmp_path / f'r{k}.sql')
        p.run_driver()
        cr = om.CaseReader(str(tmp_path / f'r{k}.sql'))
        runs.append(
            [
                (c, float(cr.get_case(c).get_val('x')[0]))
                for c in cr.list_cases('driver', out_stream=None)
            ]
        )
    assert runs[0] == runs[1]
    p = build(rr(seed=12), tmp_path / 'r2.sql')
    p.run_driver()
    cr = om.CaseReader(str(tmp_path / 'r2.sql'))
    other = [
        (c, float(cr.get_case(c).get_val('x')[0])) for c in cr.list_cases('driver', out_stream=None)
    ]
    assert other != runs[0]


def test_feasible_first_optimum_stops_at_check(tmp_path):
    d = rr(operational_constraints=[])
    p = build(d, tmp_path / 'rr.sql', x0=2.05)
    p.run_driver()
    assert d.stage_summary['check'].get('feasible') is True
    assert 'search' not in d.stage_summary


def test_radius_from_switches(tmp_path):
    d = rr(radius_from_switches=True)
    p = build(d, tmp_path / 'rr.sql')
    p.run_driver()
    assert d.radius_used is not None and 0.0 < d.radius_used <= 1.0


class IslandsWithState(om.ExplicitComponent):
    """The islands problem with a 'state' s that must satisfy s = x^2 (like a trim unknown)."""

    def setup(self):
        self.add_input('x', 3.6)
        self.add_input('s', 3.6**2)
        self.add_output('f')
        self.add_output('g')
        self.add_output('c')
        self.declare_partials('*', '*')

    def compute(self, i, o):
        o['f'] = (i['x'] - 2.2) ** 2
        o['g'] = np.cos(2 * np.pi * i['x'])
        o['c'] = i['s'] - i['x'] ** 2

    def compute_partials(self, i, J):
        J['f', 'x'] = 2 * (i['x'] - 2.2)
        J['f', 's'] = 0.0
        J['g', 'x'] = -2 * np.pi * np.sin(2 * np.pi * i['x'])
        J['g', 's'] = 0.0
        J['c', 'x'] = -2 * i['x']
        J['c', 's'] = 1.0


def build_state(driver, path):
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', IslandsWithState(), promotes=['*'])
    p.model.add_design_var('x', lower=0.0, upper=4.0)
    p.model.add_design_var('s', lower=0.0, upper=16.0)
    p.model.add_objective('f')
    p.model.add_constraint('g', lower=0.8)
    p.model.add_constraint('c', equals=0.0)
    p.driver = driver
    p.driver.add_recorder(om.SqliteRecorder(str(path)))
    setup_problem(p)
    return p


def test_search_variables_and_sample_hook_keep_the_state_consistent(tmp_path):
    # sampling the state too can never meet the equality: the search fails
    d = rr(max_samples=20)
    p = build_state(d, tmp_path / 'all.sql')
    assert not p.run_driver().success
    assert d.stage_summary['search']['feasible'] is False

    def solve_state(prob):
        prob.set_val('s', prob.get_val('x') ** 2)

    d = rr(max_samples=20, search_variables=['x'], sample_hook=solve_state)
    p = build_state(d, tmp_path / 'hook.sql')
    assert p.run_driver().success
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    assert p.get_val('s')[0] == pytest.approx(BEST_X**2, abs=1e-6)


def test_unknown_search_variable_is_refused(tmp_path):
    p = build_state(rr(search_variables=['nope']), tmp_path / 'x.sql')
    with pytest.raises(RuntimeError, match='nope'):
        p.run_driver()


def test_search_batches_end_at_the_first_feasible_sample_in_order(tmp_path):
    """Batches of 4: the search ends with its batch, at the sample a batch of 1 stops at."""
    one = rr(radius=0.1, seed=0, max_samples=200)
    p1 = build(one, tmp_path / 'one.sql')
    p1.run_driver()
    four = rr(radius=0.1, seed=0, max_samples=200, search_batch=4)
    p4 = build(four, tmp_path / 'four.sql')
    p4.run_driver()
    n1 = one.stage_summary['search']['evaluations']
    n4 = four.stage_summary['search']['evaluations']
    assert n1 > 4  # several batches
    assert n4 == 4 * -(-n1 // 4)  # the batch that holds sample n1, to its end
    assert four.stage_summary['search']['x'] == one.stage_summary['search']['x']
    assert p4.get_val('x')[0] == pytest.approx(p1.get_val('x')[0], abs=1e-12)
    assert p4.get_val('y')[0] == pytest.approx(p1.get_val('y')[0], abs=1e-12)


def test_a_local_run_on_its_iteration_limit_prints_no_failure_banner(tmp_path, capsys):
    # ScipyOptimizeDriver prints 'Optimization FAILED.' with scipy's message whenever a run ends
    # unconverged; a staged driver keeps the message in its stage row and prints nothing
    d = rr(maxiter=2)
    p = build(d, tmp_path / 'rr.sql', x0=3.6)
    p.run_driver()
    out = capsys.readouterr().out
    assert 'Optimization FAILED' not in out and 'Iteration limit' not in out, out
    messages = [row.get('message') for row in d.stage_summary.values()]
    assert any(m and 'Iteration limit reached' in m for m in messages), d.stage_summary
    # a plain ScipyOptimizeDriver run still prints it (what the filter relies on)
    plain = build(
        om.ScipyOptimizeDriver(optimizer='SLSQP', maxiter=2, disp=False), tmp_path / 'p.sql', 1.0
    )
    plain.run_driver()
    assert 'Optimization FAILED.\nIteration limit reached' in capsys.readouterr().out


def test_the_banner_filter_passes_everything_else_on():
    import io

    from scmdao.drivers.staged import _BannerFilter

    out = io.StringIO()
    f = _BannerFilter(out)
    f.write('iter 1\nOptim')  # a partial line that could still become the banner is held
    assert out.getvalue() == 'iter 1\n'
    f.write('ization FAILED.\nIteration limit reached\nsecond line of a message\n' + '-' * 35)
    f.write('\nafter')  # a partial line that cannot be the banner is passed on as it comes
    assert out.getvalue() == 'iter 1\nafter'
    f.write(' the run\nOptimization FAILED')
    f.close_line()  # the end of a stage passes on what is held
    assert out.getvalue() == 'iter 1\nafter the run\nOptimization FAILED'
    assert f.writable() and f.encoding == out.encoding


class FailsInRestricted(om.ExplicitComponent):
    """
    An extra output t = 0 whose analysis fails at the design of the 8th evaluation of the
    restricted stage, and at that design ever after (a failure zone found on the way).
    """

    def initialize(self):
        self.armed, self.calls, self.bad = False, 0, None

    def setup(self):
        self.add_input('x', 3.6)
        self.add_input('y', 0.0)
        self.add_output('t')  # depends on nothing: no partials

    def compute(self, i, o):
        here = (float(i['x'][0]), float(i['y'][0]))
        if self.armed:
            self.calls += 1
            if self.calls == 8:
                self.bad = here
        if self.bad is not None and np.allclose(here, self.bad, rtol=0.0, atol=1e-12):
            raise om.AnalysisError(f'{here} is in a failure zone found by the restricted stage')
        o['t'] = 0.0


def test_a_failed_restricted_stage_ends_at_its_best_feasible_point(tmp_path):
    comp = FailsInRestricted()

    def arm(prob, stage):
        comp.armed = stage == 'restricted'

    d = rr(radius=0.1, seed=0, max_samples=200, stage_hook=arm)
    p = build(d, tmp_path / 'rr.sql', expensive=comp)
    p.run_driver()
    assert d.stage_summary['restricted']['error'] is not None  # it stopped on the failure
    cr = om.CaseReader(str(tmp_path / 'rr.sql'))
    cases = [cr.get_case(c) for c in cr.list_cases('driver', out_stream=None)]
    restricted = [
        c
        for c in cases
        if c.name.startswith('restricted') and c.success and c['g'][0] >= 0.8 - 1e-6
    ]
    sample = [c for c in cases if c.name.startswith('search') and c.success and c['g'][0] >= 0.8]
    best = min(c['f'][0] for c in restricted)
    # the restricted stage improved on the sample before it failed, and the driver keeps that
    assert best < sample[0]['f'][0] - 1e-6
    assert p.get_val('f')[0] == pytest.approx(best, rel=1e-12)
    assert p.get_val('g')[0] >= 0.8 - 1e-9


def test_a_search_that_finds_nothing_reports_the_values_of_the_design_it_reports(tmp_path):
    # radius 0.01 around the unconstrained optimum (2.2, 1): no sample reaches a strip
    d = rr(radius=0.01, seed=0, max_samples=5)
    p = build(d, tmp_path / 'rr.sql')
    assert p.run_driver().success is False
    x, y = p.get_val('x')[0], p.get_val('y')[0]
    assert (x, y) == pytest.approx((2.2, 1.0), abs=1e-6)  # the first stage's optimum
    # the outputs are the model's at that design, not the last sample's
    assert p.get_val('f')[0] == pytest.approx((x - 2.2) ** 2 + (y - 1.0) ** 2, abs=1e-15)
    assert p.get_val('g')[0] == pytest.approx(np.cos(2 * np.pi * x), abs=1e-15)
    cr = om.CaseReader(str(tmp_path / 'rr.sql'))
    last = cr.get_case(cr.list_cases('driver', out_stream=None)[-1])
    assert last.name.startswith('final') and last['x'][0] == pytest.approx(x, abs=0)
