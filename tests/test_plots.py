"""History and configuration plots from a study's recorder file, and `scmdao plot`."""

import json

import numpy as np
import openmdao.api as om
import pytest

from scmdao.cli import main
from scmdao.drivers.random_restart import RandomRestartDriver
from scmdao.problem import plots
from scmdao.problem.case import load_case
from scmdao.problem.plots import plot_configuration, plot_history
from scmdao.problem.study import run_study

MIN_PNG_BYTES = 20_000


@pytest.fixture(scope='module')
def a1(tmp_path_factory):
    out = tmp_path_factory.mktemp('plots') / 'a1'
    summary = run_study(load_case('cases/a1_reduced.toml'), out, quiet=True, n2_dir=None)
    return out, summary


def test_run_study_writes_both_plots(a1):
    out, _ = a1
    for name in ('history.png', 'configuration.png'):
        p = out / name
        assert p.is_file() and p.stat().st_size > MIN_PNG_BYTES, name
        assert p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_history_is_read_from_the_recorder(a1, tmp_path):
    out, summary = a1
    fig, data = plot_history(out / 'cases.sql', tmp_path / 'h.png')
    assert (tmp_path / 'h.png').stat().st_size > MIN_PNG_BYTES
    assert len(fig.axes) == 3
    cr = om.CaseReader(str(out / 'cases.sql'))
    n = len(cr.list_cases('driver', recurse=False, out_stream=None))
    assert data['iteration'].size == n and data['n_failed'] == 0
    assert np.all(np.diff(data['counter']) > 0)
    # the last objective is the summary's range
    obj = data['objective']
    assert obj.shape == (n,)
    assert obj[np.isfinite(obj)][-1] == pytest.approx(summary['performance']['range_m'], rel=1e-12)
    # every design-variable entry, vector ones included, normalized into [0, 1]
    assert {'cavitator_diameter', 'speed', 'level_trim.fin_angles[3]'} <= set(data['design'])
    assert 'level_trim.fin_angles' not in data['design']
    for label, x in data['design'].items():
        assert x.shape == (n,)
        assert np.all((x >= -1e-9) & (x <= 1 + 1e-9)), label
    lo, hi = summary['bounds']['speed']
    assert data['design']['speed'][-1] == pytest.approx(
        (summary['design']['speed'] - lo) / (hi - lo), abs=1e-9
    )
    # constraints: bounds from the recorder's metadata, feasible (g <= 0) at the optimum
    g = data['constraints']
    assert {'cavity_clearance', 'level_trim.force_residual[0]', 'level_trim.fin_immersion[2]'} <= (
        set(g)
    )
    assert data['constraint_relations']['cavity_clearance'] == '<= 0, /0.01'
    assert data['constraint_relations']['level_trim.fin_immersion[2]'] == '>= 0, /0.1'
    assert max(v[-1] for v in g.values()) <= 1e-6
    clearance = summary['constraints']['cavity_clearance']
    assert g['cavity_clearance'][-1] == pytest.approx(clearance / 0.01, abs=1e-12)
    assert set(data['stages']) == {''}


def test_configuration_nominal_against_the_optimum(a1, tmp_path):
    out, summary = a1
    fig, data = plot_configuration(out / 'cases.sql', tmp_path / 'c.png')
    assert (tmp_path / 'c.png').stat().st_size > MIN_PNG_BYTES
    assert len(fig.axes) == 2
    assert all(ax.get_aspect() == 1.0 for ax in fig.axes)
    opt = data['optimal']
    for n in ('cavitator_diameter', 'speed'):
        assert data['source'][n] == 'design variable'
        assert opt[n] == pytest.approx(summary['design'][n], rel=1e-12)
    # A1 keeps the body fixed: recorded as model outputs, not design variables
    assert data['source']['fin_span'] == data['source']['nose_radius'] == 'recorded'
    assert opt['length'] == data['nominal']['length'] == 4.0
    assert data['range'] == pytest.approx(summary['performance']['range_m'], rel=1e-12)
    assert data['mass'] == pytest.approx(summary['performance']['mass_kg'], rel=1e-12)
    assert data['nominal_range'] == pytest.approx(summary['nominal']['range_m'])
    assert 'range' in fig.axes[1].get_title() and 'mass' in fig.axes[1].get_title()


class Islands(om.ExplicitComponent):
    """f = (x - 2.2)^2 + (y - 1)^2, g = cos(2 pi x) >= 0.8; fails for 2.27 < x < 2.33."""

    def setup(self):
        self.add_input('x', 3.6)
        self.add_input('y', 0.0)
        self.add_output('f')
        self.add_output('g')
        self.add_output('v', np.zeros(2))
        self.declare_partials('*', '*')

    def compute(self, i, o):
        x = i['x'][0]
        if x > 3.95 or 2.27 < x < 2.33:
            raise om.AnalysisError(f'x = {x} is in a failure zone')
        o['f'] = (i['x'] - 2.2) ** 2 + (i['y'] - 1.0) ** 2
        o['g'] = np.cos(2 * np.pi * i['x'])
        o['v'] = [i['x'][0] + i['y'][0], i['x'][0] - i['y'][0]]

    def compute_partials(self, i, J):
        J['f', 'x'] = 2 * (i['x'] - 2.2)
        J['f', 'y'] = 2 * (i['y'] - 1.0)
        J['g', 'x'] = -2 * np.pi * np.sin(2 * np.pi * i['x'])
        J['g', 'y'] = 0.0
        J['v', 'x'] = [[1.0], [1.0]]
        J['v', 'y'] = [[1.0], [-1.0]]


@pytest.fixture(scope='module')
def failing(tmp_path_factory):
    path = tmp_path_factory.mktemp('plots') / 'rr' / 'cases.sql'
    path.parent.mkdir()
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', Islands(), promotes=['*'])
    p.model.add_design_var('x', lower=0.0, upper=4.0)
    p.model.add_design_var('y', lower=-1.0, upper=2.0)
    p.model.add_objective('f')
    p.model.add_constraint('g', lower=0.8)
    p.model.add_constraint('v', lower=[-10.0, -5.0], upper=10.0, ref=10.0)
    # a ball around the unconstrained optimum (2.2, 1) that covers the failure zone
    p.driver = RandomRestartDriver(
        optimizer='SLSQP',
        tol=1e-10,
        disp=False,
        radius=0.1,
        seed=0,
        max_samples=200,
        operational_constraints=['g'],
    )
    p.driver.add_recorder(om.SqliteRecorder(str(path)))
    p.setup()
    p.run_driver()
    p.cleanup()
    return path


def test_failed_cases_are_marked_not_plotted(failing):
    cr = om.CaseReader(str(failing))
    cases = cr.get_cases('driver', recurse=False)
    n_failed = sum(1 for c in cases if not c.success)
    assert n_failed > 0
    fig, data = plot_history(failing, failing.with_name('history.png'))
    assert failing.with_name('history.png').stat().st_size > MIN_PNG_BYTES
    assert data['n_failed'] == n_failed == data['failed'].size
    failed = data['failed']
    assert not data['success'][failed].any()
    # no value is drawn for a failed case (its recorded outputs are stale) ...
    assert np.all(np.isnan(data['objective'][failed]))
    assert all(np.all(np.isnan(g[failed])) for g in data['constraints'].values())
    assert all(np.all(np.isnan(x[failed])) for x in data['design'].values())
    # ... but a red cross: along the bottom of (a) and (b), at the attempted design in (c)
    for ax in fig.axes:
        crosses = [ln for ln in ax.get_lines() if ln.get_marker() == 'x']
        assert crosses and all(ln.get_color() == 'red' for ln in crosses)
        assert sum(len(ln.get_xdata()) for ln in crosses) >= n_failed
    assert np.all(np.isfinite(data['failed_design']['x']))
    by_name = {c.name: c for c in cases}
    k = failed[0]
    x_tried = by_name[data['names'][k]].get_val('x')[0]
    assert data['failed_design']['x'][0] == pytest.approx(x_tried / 4.0)
    assert 2.27 < x_tried < 2.33
    # stages from the case-name prefixes, in the recorder's order
    assert data['stages'][0] == 'unconstrained'
    assert 'search' in data['stages'] and data['stages'][k] == 'search'
    assert any(t.get_text() == 'search' for t in fig.axes[0].texts)
    # a two-sided vector constraint with a vector lower bound and a scalar upper bound
    assert data['constraint_relations']['v[0]'] == 'in [-10, 10], /10'
    assert data['constraint_relations']['v[1]'] == 'in [-5, 10], /10'
    ok = data['success']
    v0 = np.array([c.get_val('v')[0] for c in cases])[ok]
    assert data['constraints']['v[0]'][ok] == pytest.approx(np.maximum(-10 - v0, v0 - 10) / 10)


def test_configuration_of_a_foreign_recorder_falls_back_to_nominal(failing):
    _, data = plot_configuration(failing)
    assert set(data['source'].values()) == {'nominal'}
    assert data['optimal'] == data['nominal']
    assert data['range'] is None and data['mass'] is None


def test_cli_plot(a1, tmp_path, capsys):
    out, _ = a1
    assert main(['plot', str(out / 'cases.sql'), '--out', str(tmp_path / 'figs')]) == 0
    printed = capsys.readouterr().out.split()
    expected = [
        str(tmp_path / 'figs' / 'history.png'),
        str(tmp_path / 'figs' / 'configuration.png'),
    ]
    assert printed == expected
    for p in expected:
        assert (tmp_path / 'figs' / p.rsplit('/', 1)[1]).stat().st_size > MIN_PNG_BYTES
    # default: next to the recorder file
    (out / 'history.png').unlink()
    assert main(['plot', str(out / 'cases.sql')]) == 0
    assert capsys.readouterr().out.split()[0] == str(out / 'history.png')
    assert (out / 'history.png').stat().st_size > MIN_PNG_BYTES
    assert main(['plot', str(tmp_path / 'missing.sql')]) == 2


def test_a_plotting_error_keeps_the_summary(tmp_path, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError('no plots today')

    monkeypatch.setattr(plots, 'write_plots', broken)
    out = tmp_path / 'a1'
    s = run_study(load_case('cases/a1_reduced.toml'), out, quiet=True, n2_dir=None)
    assert s['success']
    assert json.loads((out / 'summary.json').read_text())['success']
    assert 'no plots today' in capsys.readouterr().err
    assert not (out / 'history.png').exists()
