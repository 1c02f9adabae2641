"""Design-space maps: the map-point components, the driver's records, failures, reading back."""

import json

import numpy as np
import openmdao.api as om
import pytest

from scmdao.cli import main
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.maneuver import maneuver_comp
from scmdao.maneuver.result import ManeuverError
from scmdao.maps.margin_comp import ManeuverMargin
from scmdao.maps.model import MapError, map_grid
from scmdao.maps.reader import read_map
from scmdao.maps.run import run_map
from scmdao.problem.case import load_case
from scmdao.trim.residuals import initial_guess
from scmdao.trim.solve import _X_SCALE, PARAMETER_NAMES, _design_params, _trim_nlp
from scmdao.trim.trim_solve_comp import TrimSolve
from tests.partials import check_component_partials

NOMINAL = nominal_design()


def test_trim_solve_nominal_figure_and_partials():
    prob = check_component_partials(
        TrimSolve(),
        of=['thrust', 'fin_immersion', 'planing_margin'],
        form='central',
        step=1e-5,
        rtol=2e-3,
        atol=1e-3,
    )
    # SPEC section 10: level-trim thrust of the nominal vehicle at 78 m/s
    assert prob.get_val('thrust')[0] == pytest.approx(18317.6, rel=1e-4)
    assert prob.get_val('trim_residual_norm')[0] < 1e-8


def test_trim_solve_thrust_partials_equal_envelope_theorem():
    """d(min thrust)/dp from the component's FD equals -lam_p of the trim NLP (exact)."""
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('trim', TrimSolve(), promotes=['*'])
    prob.setup()
    prob.run_model()
    jac = prob.compute_totals('thrust', list(DESIGN_INPUTS))
    solver, lbg, ubg, lbx, ubx = _trim_nlp(*_nlp_defaults(), False)
    _, p = _design_params(NOMINAL)
    pp = np.concatenate([p, [78.0, 0.0]])
    sol = solver(
        x0=initial_guess(78.0, omega=0.0) / _X_SCALE, p=pp, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx
    )
    grad = -np.asarray(sol['lam_p']).ravel() * 1e4  # the NLP minimizes thrust / 1e4
    for n in DESIGN_INPUTS:
        envelope = grad[PARAMETER_NAMES.index(n)] + (grad[-2] if n == 'speed' else 0.0)
        fd = jac['thrust', n][0, 0]
        assert fd == pytest.approx(envelope, rel=2e-4, abs=1e-2 * abs(grad).max() * 1e-3), n


def _nlp_defaults():
    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
    from scmdao.dynamics.limits import DEFAULT_LIMITS
    from scmdao.dynamics.vehicle import DEFAULT_OPTIONS

    return DEFAULT_ENVIRONMENT, DEFAULT_OPTIONS, DEFAULT_LIMITS


def test_trim_solve_failure_raises_and_leaves_no_stale_values():
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('trim', TrimSolve(), promotes=['*'])
    prob.setup()
    prob.run_model()
    prob.set_val('cavitator_diameter', 0.02)  # no trim within the control limits
    with pytest.raises(om.AnalysisError, match='trim at n = 1 did not converge'):
        prob.run_model()
    assert np.all(np.isnan(prob.get_val('thrust')))


def test_maneuver_margin_partials():
    prob = check_component_partials(
        ManeuverMargin(n_limits=3),
        values={'maneuver_time': 4.7, 'max_time': [5.5, 4.5, 4.25]},
        method='cs',
    )
    assert prob.get_val('maneuver_margin') == pytest.approx([0.8, -0.2, -0.45])


def test_map_grid_refuses_bad_requests():
    case = load_case('cases/b_active.toml')
    with pytest.raises(MapError, match="'mass' is not a design variable"):
        map_grid(case, 'mass', 'speed', 3, 3)
    with pytest.raises(MapError, match='must be an integer >= 2'):
        map_grid(case, 'cavitator_diameter', 'speed', 1, 3)
    with pytest.raises(MapError, match="'radius' has no bounds in case 'b_active'"):
        map_grid(case, 'radius', 'speed', 3, 3)
    x, y = map_grid(case, 'cavitator_diameter', 'speed', 5, 3)
    assert x == pytest.approx([0.02, 0.04, 0.06, 0.08, 0.10]) and y == pytest.approx([76, 138, 200])


@pytest.fixture(scope='module')
def small_map(tmp_path_factory):
    """A 2 x 2 map through the nominal point (0.08 m, 78 m/s), with one point that cannot trim."""
    out = tmp_path_factory.mktemp('map')
    case = load_case('cases/b_active.toml')
    s = run_map(
        case,
        grid=(2, 2),
        max_times=[5.5, 4.5],
        out_dir=out,
        quiet=True,
        x_range=(0.02, 0.08),
        y_range=(78.0, 90.0),
    )
    return out, s


@pytest.mark.integration
def test_map_nominal_point_and_records(small_map):
    out, s = small_map
    data = read_map(out / 'cases.sql')
    assert data['x_name'] == 'cavitator_diameter' and data['y_name'] == 'speed'
    assert data['x'] == pytest.approx([0.02, 0.08]) and data['y'] == pytest.approx([78, 90])
    # the nominal vehicle is grid point (i=0, j=1): SPEC section 10's nominal figures
    assert data['range'][0, 1] == pytest.approx(638.7, rel=1e-3)
    assert data['maneuver_time'][0, 1] == pytest.approx(4.99, rel=2e-3)
    assert data['config_feasible'][0, 1]
    assert list(data['feasible'][0, 1]) == [True, False]  # T_mocp 4.99 s: meets 5.5, not 4.5
    # d_c = 20 mm cannot trim: recorded as failed, with the reason, and nothing else recorded
    cr = om.CaseReader(str(out / 'cases.sql'))
    cases = [cr.get_case(n) for n in cr.list_cases('driver', recurse=False, out_stream=None)]
    assert len(cases) == 4
    failed = [c for c in cases if not c.success]
    assert len(failed) == len(data['failures']) >= 2
    for c in failed:
        assert 'level_trim' in c.msg and 'did not converge' in c.msg
        assert np.isnan(c['maneuver_time'][0]) and np.isnan(c['range'][0])
        # nor an input of a component downstream of the failed trim, from an earlier point
        assert np.isnan(c.inputs['performance.thrust'][0])
        assert np.isnan(c.inputs['maneuver_margin.maneuver_time'][0])
    assert {(f['i'], f['j']) for f in data['failures']} >= {(0, 0), (1, 0)}
    assert all(f['kind'] == 'level trim failed' for f in data['failures'])
    summary = json.loads((out / 'map.json').read_text())
    assert summary['n_failed'] == len(failed)
    # the best point for T_max = 5.5 s is the largest range among the points feasible for it
    feasible = np.asarray(data['feasible'], bool)[..., 0]
    best = np.nanmax(np.where(feasible, data['range'], np.nan))
    assert summary['best']['by_max_time']['5.5']['range'] == pytest.approx(best)


@pytest.mark.integration
def test_map_plots_from_the_recorder_alone(small_map, tmp_path, capsys):
    out, _ = small_map
    assert main(['plot', str(out / 'cases.sql'), '--out', str(tmp_path)]) == 0
    names = {'map_range.png', 'map_maneuver_time.png', 'map_feasible.png'}
    assert {p.name for p in tmp_path.iterdir()} == names
    for n in names:
        assert (tmp_path / n).stat().st_size > 10_000
    assert 'map_feasible.png' in capsys.readouterr().out


@pytest.mark.integration
def test_failed_maneuver_is_recorded_and_the_map_goes_on(tmp_path, monkeypatch):
    real = maneuver_comp.maneuver

    def failing(design, **kw):
        if design['speed'] > 80.0:
            raise ManeuverError('injected: IPOPT Infeasible_Problem_Detected')
        return real(design, **kw)

    monkeypatch.setattr(maneuver_comp, 'maneuver', failing)
    case = load_case('cases/b_active.toml')
    run_map(
        case, grid=(2, 2), out_dir=tmp_path, quiet=True, x_range=(0.075, 0.08), y_range=(78.0, 82.0)
    )
    data = read_map(tmp_path / 'cases.sql')
    # the nominal point (i=0, j=1) is untouched and the map went on past the injected failures
    assert data['maneuver_time'][0, 1] == pytest.approx(4.99, rel=2e-3)
    assert not data['maneuver_ok'][1].any()
    kinds = {(f['i'], f['j']): f for f in data['failures']}
    assert {(1, 0), (1, 1)} <= set(kinds)
    for ij in ((1, 0), (1, 1)):
        assert kinds[ij]['kind'] == 'maneuver failed' and 'injected' in kinds[ij]['reason']
    # the trims of those points succeeded and are on the map; no T_max is met there
    assert np.isfinite(data['range'][1]).all()
    assert not data['feasible'][1].any()


@pytest.mark.integration
def test_an_incomplete_map_is_refused(small_map, tmp_path):
    import shutil
    import sqlite3

    out, _ = small_map
    shutil.copy(out / 'cases.sql', tmp_path / 'cases.sql')
    with sqlite3.connect(tmp_path / 'cases.sql') as db:
        db.execute("DELETE FROM driver_iterations WHERE iteration_coordinate LIKE '%|3'")
    with pytest.raises(ValueError, match=r'3 points recorded .* 2 x 2 grid: .* missing: \[3\]'):
        read_map(tmp_path / 'cases.sql')


def test_trim_solve_fails_the_analysis_of_a_design_the_geometry_cannot_realize():
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('trim', TrimSolve(), promotes=['*'])
    prob.setup()
    prob.set_val('fin_root_x', 1.0)  # ahead of the cone: not realizable
    with pytest.raises(om.AnalysisError, match="'fin_root_x' = 1.0 m is outside"):
        prob.run_model()
    assert np.all(np.isnan(prob.get_val('thrust')))
