"""GlobalSearchDriver on small analytic problems with disconnected feasible regions."""

import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import numpy as np  # noqa: E402
import openmdao.api as om  # noqa: E402
import pytest  # noqa: E402

from scmdao.drivers.global_search import GlobalSearchDriver  # noqa: E402
from scmdao.drivers.random_restart import RandomRestartDriver  # noqa: E402
from scmdao.problem.case import CaseError, case_from_dict  # noqa: E402
from tests.drivers.test_random_restart import BEST_X, build  # noqa: E402


def gs(**kw):
    opts = dict(optimizer='SLSQP', tol=1e-10, disp=False, n_samples=32, seed=0)
    opts.update(kw)
    return GlobalSearchDriver(**opts)


def cases_of(path):
    cr = om.CaseReader(str(path))
    return [cr.get_case(n) for n in cr.list_cases('driver', out_stream=None)]


def test_plain_slsqp_ends_on_the_worse_island_global_search_finds_the_better(tmp_path):
    plain = build(
        om.ScipyOptimizeDriver(optimizer='SLSQP', tol=1e-10, disp=False),
        tmp_path / 'plain.sql',
        x0=2.95,
    )
    plain.run_driver()
    assert plain.get_val('x')[0] == pytest.approx(3.0 - (BEST_X - 2.0), abs=1e-6)  # 2.8976
    d = gs()
    p = build(d, tmp_path / 'gs.sql', x0=2.95)
    assert p.run_driver().success
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    assert p.get_val('y')[0] == pytest.approx(1.0, abs=1e-3)
    # f = 0.0095 on the strip around 2, against 0.4866 on the strip around 3
    assert p.get_val('f')[0] == pytest.approx((BEST_X - 2.2) ** 2, abs=1e-6)
    assert list(d.stage_summary) == ['sample', 'screen', 'local', 'final']
    assert d.stage_summary['sample']['evaluations'] == 32
    assert d.stage_summary['final']['feasible'] is True
    p.cleanup()
    cases = cases_of(tmp_path / 'gs.sql')
    names = [c.name for c in cases]
    assert len(names) == len(set(names))  # no case overwrites another
    stages = {n.split('_rank')[0] for n in names}
    # the run from the start, then one from each of 3 candidates; each polished from where it
    # ended (no expensive or relaxed constraints here: the run again)
    local = {f'local{j}{tag}' for j in range(4) for tag in ('', '_polish')}
    assert stages == {'sample', 'screen', 'final'} | local
    runs = d.stage_summary['local']['runs']
    assert all(r['polished'] for r in runs)
    # the run from the start (no sample) ends where plain SLSQP does, on the worse island
    assert runs[0]['sample'] is None
    assert runs[0]['objective'] == pytest.approx((3.0 - (BEST_X - 2.0) - 2.2) ** 2, abs=1e-6)
    # the Islands model fails for x > 3.95 and 2.27 < x < 2.33: failed samples are recorded
    failed = [c for c in cases if not c.success]
    assert len(failed) == d.stage_summary['sample']['failures'] > 0
    assert all('failure zone' in c.msg for c in failed)


def test_relaxed_constraints_are_left_out_of_the_initial_run_and_of_the_relaxed_pass(tmp_path):
    # the reference strategy from 2.95 with g relaxed: its optimum without g, (2.2, 1), violates
    # g, and SLSQP with g from there reaches the better island, where SLSQP from 2.95 does not
    d = gs(n_samples=8, n_starts=1, relaxed_constraints=['g'])
    p = build(d, tmp_path / 'gs.sql', x0=2.95)
    assert p.run_driver().success
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    first = d.stage_summary['local']['runs'][0]
    assert first['sample'] is None and first['cheap_success'] is True
    assert first['objective'] == pytest.approx((BEST_X - 2.2) ** 2, abs=1e-8)
    # each run that ended well had its relaxed pass, infeasible here (g is violated without g),
    # so the run was made again from its end
    for run in d.stage_summary['local']['runs']:
        assert run['relaxed'] is False and 'polished' in run
    p.cleanup()
    cases = cases_of(tmp_path / 'gs.sql')
    stages = {c.name.split('_rank')[0] for c in cases}
    assert {
        'local0_cheap',
        'local0_check',
        'local0_relaxed_cheap',
        'local0_relaxed_check',
    } <= stages
    checks = [c for c in cases if c.name.startswith('local0_check')]
    assert len(checks) == 1
    assert checks[0].get_val('g')[0] == pytest.approx(np.cos(2 * np.pi * 2.2), abs=1e-5)


class Expensive(om.ExplicitComponent):
    """
    t = y, the expensive constraint t <= 0.3, that fails (AnalysisError) for x > 2.5.

    Its stage hook switches it off in the sample stage, the first part of each local run
    (``local_cheap``) and RandomRestart's first stage: the output is then NaN. ``counts``
    holds its evaluations by stage.
    """

    def setup(self):
        self.add_input('x', 3.6)  # the defaults of Islands, which shares the inputs
        self.add_input('y', 0.0)
        self.add_output('t')
        self.declare_partials('t', 'y', val=1.0)
        self.active, self.stage, self.counts = True, None, {}

    def compute(self, i, o):
        if not self.active:
            o['t'] = np.nan
            return
        self.counts[self.stage] = self.counts.get(self.stage, 0) + 1
        if i['x'][0] > 2.5:
            raise om.AnalysisError(f'x = {i["x"][0]} is outside the expensive region')
        o['t'] = i['y']


def stage_hook(prob, stage):
    comp = prob.model.e
    comp.stage = stage
    comp.active = stage not in ('sample', 'unconstrained', 'local_cheap')


def build_expensive(driver, path, x0=2.95):
    return build(driver, path, x0=x0, expensive=Expensive())


#: The optimum with t <= 0.3: x on the strip around 2, y = 0.3.
BEST_T = (BEST_X - 2.2) ** 2 + 0.7**2  # 0.4995


def expensive_driver(**kw):
    opts = dict(n_samples=64, n_screen=6, expensive_constraints=['t'], stage_hook=stage_hook)
    return gs(**{**opts, **kw})


@pytest.mark.parametrize('cheap_first', [True, False])
def test_expensive_constraint_is_evaluated_at_screened_points_only(tmp_path, cheap_first):
    n_screen = 6
    d = expensive_driver(n_screen=n_screen, cheap_first=cheap_first)
    p = build_expensive(d, tmp_path / 'gs.sql')
    assert p.run_driver().success
    assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
    assert p.get_val('y')[0] == pytest.approx(0.3, abs=1e-6)
    assert p.get_val('f')[0] == pytest.approx(BEST_T, abs=1e-6)
    s = d.stage_summary
    # never in the sample stage; n_screen times in the screen stage; then in the local runs
    counts = p.model.e.counts
    assert counts == {'screen': n_screen, 'local': s['local']['evaluations'], 'final': 1}
    assert s['sample']['evaluations'] == 64 and s['screen']['evaluations'] == n_screen
    # the screened samples are the best cheap-feasible, some on the strip around 3, where the
    # expensive analysis fails: recorded as failed, treated as infeasible
    assert s['screen']['failures'] > 0
    # and none of the screened is feasible (t = y > 0.3): the local runs start from the least
    # violating, and reach y = 0.3
    assert s['screen']['feasible'] == 0
    runs = s['local']['runs']
    if cheap_first:
        # every run optimized without t first: its optimum (y = 1 on the strip) violates
        # t <= 0.3, so the run with every constraint followed
        assert all('cheap_success' in r for r in runs)
        assert 'local_cheap' not in counts
    else:
        assert not any('cheap_success' in r for r in runs)
    p.cleanup()
    cases = cases_of(tmp_path / 'gs.sql')
    failed = [c for c in cases if not c.success]
    assert len(failed) == sum(row['failures'] for row in s.values())
    screen_failed = [c for c in failed if c.name.startswith('screen')]
    assert len(screen_failed) == s['screen']['failures']
    assert all('expensive region' in c.msg for c in screen_failed)
    assert all(c.get_val('x')[0] > 2.5 for c in screen_failed)
    # the sample stage saw no value of t (NaN): it judged on the cheap constraints only
    samples = [c for c in cases if c.name.startswith('sample') and c.success]
    assert all(np.isnan(c.get_val('t')[0]) for c in samples)


def test_random_restart_from_the_same_start_finds_no_feasible_design(tmp_path):
    # its first optimum (2.1024, 1) violates t <= 0.3 by 0.7; the ball of radius 0.15 (0.45
    # in y) around it holds no feasible point
    d = RandomRestartDriver(
        optimizer='SLSQP',
        tol=1e-10,
        disp=False,
        radius=0.15,
        seed=3,
        max_samples=50,
        operational_constraints=['t'],
        stage_hook=stage_hook,
    )
    p = build_expensive(d, tmp_path / 'rr.sql')
    assert not p.run_driver().success
    assert d.stage_summary['search']['feasible'] is False


def _recorded(path):
    return [(c.name, c.success, float(c['x'][0]), float(c['y'][0])) for c in cases_of(path)]


def test_same_seed_same_cases_and_the_latin_hypercube_sampler(tmp_path):
    runs = []
    for k, kw in enumerate([{}, {}, {'seed': 1}, {'sampler': 'lhs'}]):
        d = gs(**kw)
        p = build(d, tmp_path / f'r{k}.sql', x0=2.95)
        assert p.run_driver().success
        assert p.get_val('x')[0] == pytest.approx(BEST_X, abs=1e-6)
        p.cleanup()
        runs.append(_recorded(tmp_path / f'r{k}.sql'))
    assert runs[0] == runs[1]
    samples = [[r[2:] for r in run if r[0].startswith('sample')] for run in runs]
    assert samples[2] != samples[0]  # another seed
    assert samples[3] != samples[0] and len(samples[3]) == 32  # another sampler
    # the Latin hypercube puts one sample in each of the 32 slices of x
    xs = np.array([x for x, _ in samples[3]])
    assert sorted(np.floor(xs / 4.0 * 32).astype(int)) == list(range(32))


def test_cluster_distance_keeps_one_start_per_basin(tmp_path):
    d = gs(n_starts=8, cluster_distance=0.5)
    p = build(d, tmp_path / 'c.sql', x0=2.95)
    p.run_driver()
    starts = [c for c in d.candidates if c['start'] is not None]
    xs = np.array([c['x'] for c in starts])
    for a in range(len(xs)):
        for b in range(a):
            assert np.max(np.abs(xs[a] - xs[b])) >= 0.5
    # one run from the driver's start, then one from each distinct candidate
    assert len(d.stage_summary['local']['runs']) == 1 + len(starts) < 1 + 8


@pytest.mark.parametrize(
    'kw, words',
    [
        ({'sampler': 'halton'}, ['sampler', 'halton']),
        ({'n_samples': 0}, ['n_samples']),
        ({'n_screen': 0}, ['n_screen']),
        ({'n_starts': 0}, ['n_starts']),
        ({'cluster_distance': -0.1}, ['cluster_distance']),
        ({'n_samples': 2.5}, ['n_samples']),
    ],
)
def test_bad_options_are_refused(kw, words):
    with pytest.raises((ValueError, TypeError)) as err:
        gs(**kw)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize('option', ['expensive_constraints', 'search_variables'])
def test_unknown_names_are_refused_at_run(option, tmp_path):
    p = build(gs(**{option: ['nope']}), tmp_path / 'x.sql')
    with pytest.raises(RuntimeError, match=f'{option}.*nope'):
        p.run_driver()


BASE = {'design_variables': {'speed': {'lower': 76.0, 'upper': 200.0}}}


def test_case_file_options():
    drv = case_from_dict({**BASE, 'driver': {'name': 'GlobalSearch', 'n_samples': 16}}).driver
    assert drv['n_samples'] == 16 and drv['sampler'] == 'sobol' and drv['n_screen'] == 8


@pytest.mark.parametrize(
    'table, words',
    [
        ({'sampler': 'halton'}, ['driver.sampler', 'halton', 'sobol', 'lhs']),
        ({'sampler': 3}, ['driver.sampler', 'sobol']),
        ({'n_samples': 0}, ['driver.n_samples', '>= 1']),
        ({'n_starts': 1.5}, ['driver.n_starts', 'integer']),
        ({'cluster_distance': -1.0}, ['driver.cluster_distance', '>= 0']),
        ({'radius': 0.1}, ['radius', 'RandomRestart', 'GlobalSearch']),
        ({'n_scren': 3}, ['n_scren', 'allowed']),
    ],
)
def test_bad_case_file_options_are_refused(table, words):
    with pytest.raises(CaseError) as err:
        case_from_dict({**BASE, 'driver': {'name': 'GlobalSearch', **table}})
    msg = str(err.value)
    assert len(msg.splitlines()) == 1
    for w in words:
        assert w in msg


def test_global_search_keys_need_that_driver():
    with pytest.raises(CaseError, match=r"\['n_samples'\] need driver.name = 'GlobalSearch'"):
        case_from_dict({**BASE, 'driver': {'name': 'RandomRestart', 'n_samples': 8}})


def test_resume_of_a_global_search_run_is_refused_in_one_line(tmp_path, capsys):
    from scmdao.cli import main

    text = open('cases/nominal.toml').read().replace('name = "SLSQP"', 'name = "GlobalSearch"')
    case = tmp_path / 'gs.toml'
    case.write_text(text)
    out = tmp_path / 'out'
    args = ['run', str(case), '--out', str(out), '--resume', '--quiet', '--n2-dir', str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert '--resume' in err and 'GlobalSearch' in err and 'without --resume' in err
    assert not out.exists() or not any(out.iterdir())


def test_every_case_file_option_reaches_the_driver():
    from scmdao.drivers.restart_options import GLOBAL_OPTIONS
    from scmdao.problem.builder import build_problem

    table = {
        'n_samples': 5,
        'sampler': 'lhs',
        'seed': 7,
        'n_screen': 2,
        'n_starts': 2,
        'cluster_distance': 0.25,
        'cheap_first': False,
        'polish': False,
        'include_initial': False,
    }
    assert set(table) == set(GLOBAL_OPTIONS)  # every option of the table is set here
    case = case_from_dict({**BASE, 'driver': {'name': 'GlobalSearch', **table}})
    prob = build_problem(case, recorder=None)
    for k, v in table.items():
        assert prob.driver.options[k] == v, k


def test_each_local_run_keeps_its_optimizer_message_and_prints_no_banner(tmp_path, capsys):
    d = gs(n_samples=8, n_starts=2, maxiter=2)
    build(d, tmp_path / 'gs.sql', x0=3.6).run_driver()
    assert 'Optimization FAILED' not in capsys.readouterr().out
    runs = d.stage_summary['local']['runs']
    messages = [v for run in runs for k, v in run.items() if k.endswith('message') and v]
    assert messages and all('Iteration limit reached' in m for m in messages), runs
