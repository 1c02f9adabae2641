"""History and configuration plots from a study's recorder file, and `scmdao plot`."""

import json
import shutil

import numpy as np
import openmdao.api as om
import pytest

from scmdao.cavity.cavity import cavitation_number, section_radius
from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.cli import main
from scmdao.core.errors import InputError
from scmdao.drivers.random_restart import RandomRestartDriver
from scmdao.problem import plots
from scmdao.problem.builder import build_problem
from scmdao.problem.case import load_case
from scmdao.problem.figure_data import figure_data
from scmdao.problem.plots import plot_configuration, plot_history
from scmdao.problem.study import run_study
from scmdao.trim.solve import trim
from tests.drivers.test_random_restart import Islands as DriverIslands

MIN_PNG_BYTES = 20_000


@pytest.fixture
def a1(a1_study):
    """The session's A1 study (its folder is shared: a test that writes into it uses a copy)."""
    return a1_study.out, a1_study.summary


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
    # objective, constraints, design variables, trim unknowns
    assert len(fig.axes) == 4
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
    # one line per constraint family, the worst entry of each
    fam = data['families']
    residuals = 'level trim: residuals (13), max |r| / ref (= 0)'
    immersion = 'level trim: fin_immersion, worst of 4 (>= 0, /0.1)'
    assert set(fam) == {
        residuals,
        immersion,
        'level trim: planing_margin (<= 0, /0.01)',
        'cavity_clearance (<= 0, /0.01)',
    }
    assert len(data['family_members'][residuals]) == 13
    members = [g[lb] for lb in data['family_members'][immersion]]
    assert fam[immersion] == pytest.approx(np.max(members, axis=0), rel=0, abs=0)
    assert fam[immersion][-1] == pytest.approx(
        -min(summary['constraints']['level_trim.fin_immersion']) / 0.1, rel=1e-12
    )
    lines = [ln for ln in fig.axes[1].get_lines() if not ln.get_label().startswith('_')]
    assert sorted(ln.get_label() for ln in lines) == sorted(fam)
    # the design variables named at the line ends, the 15 trim unknowns apart, one legend entry
    assert {t.get_text() for t in fig.axes[2].texts} == {'cavitator_diameter', 'speed'}
    assert fig.axes[2].get_legend() is None
    assert len(fig.axes[3].get_lines()) == 15 + 1
    assert [t.get_text() for t in fig.axes[3].get_legend().get_texts()] == [
        'level trim unknowns (15)'
    ]
    assert set(data['unknown_groups'].values()) == {'level_trim'}
    assert len(data['unknown_groups']) == 15


def test_configuration_nominal_against_the_optimum(a1, tmp_path):
    out, summary = a1
    fig, data = plot_configuration(out / 'cases.sql', tmp_path / 'c.png')
    assert (tmp_path / 'c.png').stat().st_size > MIN_PNG_BYTES
    # side view and section of the nominal vehicle, then of the optimal one
    assert len(fig.axes) == 4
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
    assert 'range' in fig.axes[2].get_title() and 'mass' in fig.axes[2].get_title()


def _cavity_line(ax):
    lines = [ln for ln in ax.get_lines() if ln.get_label() == 'cavity']
    assert len(lines) == 1
    return lines[0]


def test_configuration_draws_the_cavity_at_level_trim(a1):
    out, summary = a1
    fig, data = plot_configuration(out / 'cases.sql')
    cr = om.CaseReader(str(out / 'cases.sql'))
    case = cr.get_case(data['case_name'])
    opt, cav = data['optimal'], data['optimal_cavity']
    assert data['optimal_trim'] == 'recorded' and data['nominal_trim'] == 'solved'
    # the drawn upper wall at the afterbody station: the cavity model's radius there, off the
    # axis by the section's offset
    x_aft = opt['length'] - opt['aft_length']
    line = _cavity_line(fig.axes[2])
    x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    k = int(np.flatnonzero(x == x_aft)[0])
    r_model = float(case.get_val('cavity_radius_afterbody')[0])
    assert y[k] - cav['offset'][k, 1] == pytest.approx(r_model, abs=1e-9)
    assert cav['afterbody_radius'] == pytest.approx(r_model, abs=1e-9)
    assert cav['sigma'] == pytest.approx(float(case.get_val('cavitation_number')[0]), rel=1e-12)
    # the fins' immersion: the trim's, and the wetted part of fin 1 (up) drawn with that height
    immersion = case.get_val('level_trim.fin_immersion')
    assert cav['fin_immersion'] == pytest.approx(immersion, abs=1e-9)
    assert summary['constraints']['level_trim.fin_immersion'] == pytest.approx(immersion)
    wet = [p for p in fig.axes[2].patches if p.get_label() == 'fin span outside the cavity']
    assert len(wet) == 1
    assert wet[0].get_height() == pytest.approx(min(immersion[0], opt['fin_span']), abs=1e-12)
    assert wet[0].get_y() + wet[0].get_height() == pytest.approx(opt['radius'] + opt['fin_span'])
    # the nominal vehicle in its own cavity (solved trim, default environment), drawn on top
    nom, cav_nom = data['nominal'], data['nominal_cavity']
    sigma = cavitation_number(nom['speed'], DEFAULT_ENVIRONMENT)
    line = _cavity_line(fig.axes[0])
    x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    k = int(np.flatnonzero(x == nom['length'] - nom['aft_length'])[0])
    r_nom = section_radius(nom['cavitator_diameter'], sigma, x[k])
    assert y[k] - cav_nom['offset'][k, 1] == pytest.approx(r_nom, abs=1e-9)
    t = trim(nom)
    assert cav_nom['fin_immersion'] == pytest.approx(
        [t.constraints[f'fin_immersion_{i}'] for i in range(1, 5)], abs=1e-9
    )
    assert cav_nom['pitch'] == pytest.approx(t.unknowns['pitch'], abs=1e-9)
    # the section at the fins holds the cavity circle at the model's radius
    circles = [p for p in fig.axes[3].patches if getattr(p, 'radius', None) is not None]
    assert any(c.radius == pytest.approx(cav['fin_radius'], abs=1e-12) for c in circles)


class Islands(DriverIslands):
    """The RandomRestart test problem with a vector constraint v = (x + y, x - y) added."""

    def setup(self):
        super().setup()
        self.add_output('v', np.zeros(2))

    def compute(self, i, o):
        super().compute(i, o)
        o['v'] = [i['x'][0] + i['y'][0], i['x'][0] - i['y'][0]]

    def compute_partials(self, i, J):
        super().compute_partials(i, J)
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
    data = figure_data(failing)
    assert set(data['source'].values()) == {'nominal'}
    assert data['optimal']['design'] == data['nominal']['design']
    assert data['range'] is None and data['mass'] is None
    # no study stored its figure data beside it: the plot says so instead of computing it
    with pytest.raises(InputError, match='no figure data'):
        plot_configuration(failing)


@pytest.mark.integration
def test_cli_plot(a1, tmp_path, capsys):
    out = tmp_path / 'a1'
    shutil.copytree(a1[0], out)  # this test replaces the run's plots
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


def _legend_entries(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


@pytest.fixture(scope='module')
def c_type(tmp_path_factory):
    """
    A recorder of a C-type study's variables, without its analyses: every design variable and
    constraint of the C-relaxed model (the builder's names, shapes, bounds and scaling) is an
    independent value, recorded for a few cases in two stages the way RandomRestart names them.
    """
    model = build_problem(load_case('cases/c_relaxed.toml'), driver=False).model
    dvs, cons = model.get_design_vars(), model.get_constraints()
    path = tmp_path_factory.mktemp('plots') / 'c' / 'cases.sql'
    path.parent.mkdir()
    p = om.Problem(reports=False)
    groups = {}
    for name, meta in [*dvs.items(), *cons.items(), ('range', {'size': 1})]:
        group, _, var = name.rpartition('.')
        if group not in groups:
            groups[group] = p.model.add_subsystem(
                group or 'top', om.IndepVarComp(), promotes=[] if group else ['*']
            )
        groups[group].add_output(var, val=np.full(meta['size'], 0.5))
    for name, meta in dvs.items():
        p.model.add_design_var(name, lower=meta['lower'], upper=meta['upper'])
    for name, meta in cons.items():
        keys = ('lower', 'upper', 'equals', 'ref')
        p.model.add_constraint(name, **{k: meta[k] for k in keys if meta[k] is not None})
    p.model.add_objective('range', ref=-1e5)
    p.driver = om.DOEDriver(om.ListGenerator([[('speed', 80.0)], [('speed', 90.0)]]))
    p.driver.add_recorder(om.SqliteRecorder(str(path)))
    p.setup()
    p.set_val('level_trim.body_velocity', [80.0, 0.0, 0.0])
    p.run_driver(case_prefix='unconstrained')
    p.run_driver(case_prefix='search')
    p.cleanup()
    return path, dvs, cons


def test_history_of_a_c_type_study_reads_at_a_glance(c_type, tmp_path):
    path, dvs, cons = c_type
    fig, data = plot_history(path, tmp_path / 'h.png')
    assert (tmp_path / 'h.png').stat().st_size > MIN_PNG_BYTES
    # one line per constraint family: each trim's residuals, its fin immersion and planing
    # margin, and every other constraint
    fam = data['families']
    assert len(fam) == 12
    assert {'level trim: residuals (13), max |r| / ref (= 0)', 'maneuver_time (<= 40, /40)'} <= (
        set(fam)
    )
    assert 'turn trim: fin_immersion, worst of 4 (>= 0, /0.1)' in fam
    assert sum(len(m) for m in data['family_members'].values()) == sum(
        m['size'] for m in cons.values()
    )
    # at most 15 legend entries in the whole figure
    entries = _legend_entries(fig)
    assert len(entries) <= 15
    assert {'level trim unknowns (15)', 'turn trim unknowns (15)'} <= set(entries)
    assert not any('[' in e.split(' (')[0] for e in entries)  # no entry per vector element
    # the eight design variables named at their line ends, apart from the 30 trim unknowns
    top_level = {n for n in dvs if '.' not in n}
    assert len(top_level) == 8
    assert {t.get_text() for t in fig.axes[2].texts} == top_level
    assert len(data['unknown_groups']) == 30
    # the stages, marked in the order they ran
    assert data['stages'] == ['unconstrained'] * 2 + ['search'] * 2
    assert [t.get_text() for t in fig.axes[0].texts if t.get_text() in data['stages']] == [
        'unconstrained',
        'search',
    ]
