"""
The reference's strategy (SPEC section 9) on study C-active. Its first stage leaves out the
operational constraints and does not solve the maneuver (the stage hook switches it off), and
its check re-solves the trims of the candidate before judging it. From the nominal its first
stage reaches the best design known (1574.8 m), whose n = 2 turn trim holds the cavitator at its
limit, and the check accepts it; from the A2 optimum SLSQP reports (on the speed bound) it keeps
the design it converges to, 1570.08 m (docs/studies.md): where it starts decides where it ends."""

import json
import os
import warnings
from pathlib import Path

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import pytest  # noqa: E402

from scmdao.problem.case import load_case  # noqa: E402
from scmdao.problem.study import run_study  # noqa: E402

#: The A2 optimum as the A2 study reports it from the nominal (SLSQP stops short there:
#: docs/studies.md), the start of the second run.
A2_OPTIMUM = {
    'cavitator_diameter': 0.04,
    'fin_span': 0.15,
    'fin_root_x': 2.6733160892612204,
    'radius': 0.09055672595140007,
    'length': 4.5,
    'cone_length': 0.4499999999999702,
    'aft_length': 0.044999999999971584,
    'speed': 120.0,
}


def _c_active(tmp_path, name, start=None):
    case = load_case('cases/c_active.toml')
    if start is not None:
        case.design = {**case.design, **start}
    out = tmp_path / name
    run_study(case, out, quiet=True, n2_dir=tmp_path / 'n2')
    return json.loads((Path(out) / 'summary.json').read_text())


def _feasible_with_the_maneuver(s):
    assert s['success'] and s['feasible']
    assert s['performance']['maneuver_time_s'] <= 4.5
    return s


@pytest.mark.integration
def test_c_active_from_the_a2_optimum_does_not_fall_back(tmp_path):
    # reduced form of the next test (13 s instead of 55): from the A2 optimum the driver keeps
    # the better design it converges to, feasible with the turn and the maneuver
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        s = _feasible_with_the_maneuver(_c_active(tmp_path, 'from_a2', A2_OPTIMUM))
    # the summary's sensitivities (dD*/dn evaluates the turn trim alone) warn of nothing
    assert not [w for w in caught if 'final_setup' in str(w.message)]
    assert s['sensitivities']['dD_dn_m'] is not None
    assert s['performance']['range_m'] > 1570.0
    # a converged KKT point: 1.0e-8 relative on this model (SLSQP's tol is 1e-10 on the objective)
    assert s['sensitivities']['kkt_residual'] < 1e-7


@pytest.mark.slow
def test_c_active_from_the_nominal_ends_on_a_better_local_optimum_than_from_a2(tmp_path):
    # docs/studies.md: 1574.81 m from the nominal, accepted by the check (its n = 2 turn trim,
    # at the cavitator limit, found from the level trim: tests/trim/test_trim_starts.py);
    # 1570.08 m from the A2 optimum; both feasible
    a = _feasible_with_the_maneuver(_c_active(tmp_path, 'from_nominal'))
    b = _feasible_with_the_maneuver(_c_active(tmp_path, 'from_a2', A2_OPTIMUM))
    assert a['performance']['range_m'] == pytest.approx(1574.806, abs=0.01)
    assert list(a['stages']) == ['unconstrained', 'check']
    assert a['turn_controls']['cavitator_deg'] == pytest.approx(4.5, abs=1e-6)
    assert b['performance']['range_m'] == pytest.approx(1570.08, abs=0.01)
