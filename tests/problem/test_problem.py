"""The assembled OpenMDAO problem: totals, and the A1 and A2 studies end to end."""

import json
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest
from openmdao.utils.assert_utils import assert_check_totals

from scmdao.problem.builder import build_problem
from scmdao.problem.case import load_case
from scmdao.problem.study import FEASIBILITY_TOL, run_study
from scmdao.trim.calibration import NOMINAL_RANGE
from scmdao.trim.solve import trim


def test_a2_check_totals():
    prob = build_problem(load_case('cases/a2_full.toml'), driver=False)
    # perturb away from the start so that no term is at a special value
    prob.set_val('speed', 90.0)
    prob.set_val('level_trim.attitude', [0.0, 0.01, 0.0])
    prob.run_model()
    data = prob.check_totals(method='fd', form='central', step=1e-6, out_stream=None)
    assert_check_totals(data, atol=1e-4, rtol=2e-5)


def test_start_point_is_the_nominal_trim():
    prob = build_problem(load_case('cases/a1_reduced.toml'), driver=False)
    prob.run_model()
    assert prob.get_val('range')[0] == pytest.approx(NOMINAL_RANGE, rel=1e-3)
    assert np.abs(prob.get_val('level_trim.force_residual')).max() < 1e-6


@pytest.mark.parametrize(
    'name', ['a1_reduced', pytest.param('a2_full', marks=pytest.mark.integration)]
)
def test_study_converges_feasible_and_beats_nominal(name, tmp_path, request):
    case = load_case(f'cases/{name}.toml')
    if name == 'a1_reduced':  # the session's A1 study: the same run, made once
        a1 = request.getfixturevalue('a1_study')
        s, out, n2 = a1.summary, a1.out, a1.n2
    else:
        out, n2 = tmp_path / name, tmp_path / 'n2'
        s = run_study(case, out, quiet=True, n2_dir=n2)
    assert s['success'] and s['converged'] and s['feasible']
    assert s['max_constraint_violation'] <= FEASIBILITY_TOL
    assert s['performance']['range_m'] > NOMINAL_RANGE
    assert s['nominal']['range_m'] == pytest.approx(NOMINAL_RANGE, rel=1e-3)
    # the standalone lowest-thrust trim of the optimum (several starts) never needs more thrust
    # than the optimizer's trim, a trim of the same design; on A1 it is the same trim, while at
    # the A2 optimum another start finds a trim 0.7 N lower (the trim's branches, docs/model.md)
    tc = s['trim_check']
    assert tc['thrust_N'] <= s['controls']['thrust_N'] * (1.0 + 1e-9)
    if name == 'a1_reduced':
        assert tc['relative_difference'] < 1e-9
    for k, (lo, hi) in case.bounds.items():
        assert lo - 1e-9 <= s['design'][k] <= hi + 1e-9
    on_file = json.loads((out / 'summary.json').read_text())
    assert on_file['performance'] == s['performance']
    report = (out / 'report.md').read_text()
    assert 'Performance, nominal against optimal' in report
    assert (n2 / f'{name}.html').stat().st_size > 10_000
    # every driver iteration is in the recorder file, and the last one is the optimum
    cr = om.CaseReader(str(out / 'cases.sql'))
    cases = cr.list_cases('driver', out_stream=None)
    assert len(cases) == s['n_driver_iterations']
    last = cr.get_case(cases[-1])
    assert last.get_val('range')[0] == pytest.approx(s['performance']['range_m'], rel=1e-12)


def test_a1_optimum_trim_matches_standalone(a1_study):
    case = load_case('cases/a1_reduced.toml')
    s = a1_study.summary
    design = dict(case.design)
    design.update(s['design'])
    r = trim(design, env=case.environment)
    assert r.thrust == pytest.approx(s['controls']['thrust_N'], rel=1e-6)
    assert r.cavitator_angle == pytest.approx(np.deg2rad(s['controls']['cavitator_deg']), abs=1e-4)
    # the A1 optimum that calibrates the cavitator limit (tests/data/a1_optimum.json) is the
    # study's own
    ref = json.loads(Path('tests/data/a1_optimum.json').read_text())
    for k, v in ref['design'].items():
        assert s['design'][k] == pytest.approx(v, rel=1e-6), k
    assert s['performance']['range_m'] == pytest.approx(ref['range_m'], rel=1e-9)


def test_b_relaxed_check_totals_with_the_maneuver():
    """The assembled model with the turning trim and the maneuver constraint (SPEC 8)."""
    prob = build_problem(load_case('cases/b_relaxed.toml'), driver=False)
    prob.run_model()
    assert prob.get_val('maneuver_time')[0] == pytest.approx(4.99, rel=0.02)
    data = prob.check_totals(method='fd', form='central', step=1e-6, out_stream=None)
    assert_check_totals(data, atol=1e-4, rtol=2e-5)
    # the maneuver was solved once per distinct design, not once per model evaluation
    assert prob.model.maneuver.n_solves <= 5
