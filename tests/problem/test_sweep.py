"""A T_max sweep: range does not grow as T_max tightens; an impossible T_max is infeasible."""

import json

import pytest

from scmdao.problem import plots
from scmdao.problem.case import case_from_dict
from scmdao.problem.study import run_sweep


@pytest.mark.integration
def test_reduced_sweep_is_monotone_and_reports_infeasible(tmp_path, monkeypatch):
    # each point's history and configuration plots are asked for, not drawn: drawing them was a
    # third of this test's time and is what tests/problem/test_plots.py checks (a plot that fails
    # never fails a run, so drawing them here checked nothing)
    asked = []
    monkeypatch.setattr(plots, 'write_plots', lambda cases, out: asked.append((cases, out)))
    case = case_from_dict(
        {
            'name': 'sweep_test',
            'design_variables': {
                'cavitator_diameter': {'lower': 0.02, 'upper': 0.10},
                'speed': {'lower': 76.0, 'upper': 200.0},
            },
            'constraints': {
                'turn': {'load_factor': 1.1},
                'maneuver': {'max_time': 6.0, 'intervals': 8},
            },
            'sweep': {'max_time': [6.0, 5.5, 1.0]},
            # both limits bind on this model (6.0 and 5.5 s): SLSQP needs about 100 iterations
            'driver': {'maxiter': 150, 'tol': 1e-10},
        }
    )
    rows = run_sweep(case, tmp_path / 'sweep', quiet=True, n2_dir=None)
    assert [r['max_time_s'] for r in rows] == [6.0, 5.5, 1.0]
    assert rows[0]['success'] and rows[1]['success']
    # the tighter limit cannot give more range; each optimum meets its limit
    assert rows[1]['range_m'] <= rows[0]['range_m'] * (1 + 1e-6)
    for r in rows[:2]:
        assert r['maneuver_time_s'] <= r['max_time_s'] + 1e-3
    # a 40 deg turn in 1 s: no design of the set can do it, and it is not reported as an optimum
    assert not rows[2]['success'] and rows[2]['range_m'] is None
    assert rows[2]['status'].startswith('infeasible')
    table = (tmp_path / 'sweep' / 'sweep.md').read_text()
    assert '**infeasible**' in table
    assert json.loads((tmp_path / 'sweep' / 'sweep.json').read_text()) == rows
    points = [tmp_path / 'sweep' / f'tmax_{t:g}' for t in (1.0, 5.5, 6.0)]  # tightest first
    assert asked == [(p / 'cases.sql', p) for p in points]
