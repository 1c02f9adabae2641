"""A study whose SLSQP run meets a failed analysis: stopped, reported, every case readable."""

import json

import openmdao.api as om

from scmdao.problem.case import case_from_dict
from scmdao.problem.study import run_study


def test_failed_analysis_ends_slsqp_run_with_a_clear_summary(tmp_path, monkeypatch):
    """A Breguet failure after a few iterations stands in for any AnalysisError in the model."""
    from scmdao.performance import breguet

    calls = {'n': 0}
    original = breguet.BreguetRange.compute

    def failing(self, inputs, outputs):
        calls['n'] += 1
        if calls['n'] > 4:
            raise om.AnalysisError('injected failure for the test')
        original(self, inputs, outputs)

    monkeypatch.setattr(breguet.BreguetRange, 'compute', failing)
    case = case_from_dict(
        {
            'name': 'fail',
            'design_variables': {
                'cavitator_diameter': {'lower': 0.02, 'upper': 0.1},
                'speed': {'lower': 76.0, 'upper': 200.0},
            },
        }
    )
    s = run_study(case, tmp_path / 'fail', quiet=True, n2_dir=None)
    assert not s['success'] and 'injected failure' in s['error']
    assert all(v is None for v in s['performance'].values())
    on_file = json.loads((tmp_path / 'fail' / 'summary.json').read_text())
    assert on_file['error'] == s['error']
    assert 'stopped on a failed analysis' in (tmp_path / 'fail' / 'report.md').read_text()
    cr = om.CaseReader(str(tmp_path / 'fail' / 'cases.sql'))
    cases = [cr.get_case(c) for c in cr.list_cases('driver', out_stream=None)]
    assert len(cases) >= 4
    # the failed evaluation is on file, marked failed with the error (not as a success)
    assert not cases[-1].success and 'injected failure' in cases[-1].msg
    assert all(c.success for c in cases[:-1])
