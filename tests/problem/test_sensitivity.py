"""
Post-optimal sensitivities (`scmdao.problem.sensitivity`): the KKT multipliers at an optimum are
the derivatives of the optimal objective with respect to the limits. Checked on an analytic
problem with a closed-form answer, and on the full-design study against central differences of
re-optimized ranges with the mass bound moved.
"""

import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import openmdao.api as om  # noqa: E402
import pytest  # noqa: E402

from scmdao.problem.builder import build_problem  # noqa: E402
from scmdao.problem.case import load_case  # noqa: E402
from scmdao.problem.sensitivity import multipliers, study_sensitivities  # noqa: E402


def _analytic(bound):
    """max D = -(x-3)^2 - (y-2)^2 - (u-1)^2 + z, u = y, x + y <= bound, z <= 1, x <= 10."""
    prob = om.Problem(reports=False)
    prob.model.add_subsystem(
        'f',
        om.ExecComp(
            [
                'D = -(x - 3)**2 - (y - 2)**2 - (u - 1)**2 + z',
                'c = x + y',
                'link = u - y',
                'far = x',
            ]
        ),
        promotes=['*'],
    )
    for n in ('x', 'y', 'u'):
        prob.model.add_design_var(n, lower=-5.0, upper=5.0)
    prob.model.add_design_var('z', lower=0.0, upper=1.0)
    prob.model.add_objective('D', ref=-1.0)
    prob.model.add_constraint('c', upper=bound, ref=2.0)
    prob.model.add_constraint('link', equals=0.0)
    prob.model.add_constraint('far', upper=10.0)
    prob.driver = om.ScipyOptimizeDriver(optimizer='SLSQP', tol=1e-12, disp=False)
    prob.setup()
    prob.run_driver()
    return prob


def test_multipliers_of_an_analytic_problem_equal_the_closed_form():
    # with u = y the optimum is on x + y = b: x = (6 - mu) / 2, y = (6 - mu) / 4, mu = 6 - 4 b / 3
    prob = _analytic(3.0)
    assert prob.get_val('x')[0] == pytest.approx(2.0, abs=1e-7)
    m = multipliers(prob)
    assert m['constraints']['c'][0] == pytest.approx(2.0, rel=1e-7)
    assert m['constraints']['far'][0] == 0.0
    assert m['kkt_residual'] < 1e-8
    assert 'c' in m['active'] and 'link' in m['active'] and 'far' not in m['active']
    # and the multiplier is the slope of the optimal objective in the bound
    h = 1e-4
    fd = (_analytic(3.0 + h).get_val('D')[0] - _analytic(3.0 - h).get_val('D')[0]) / (2 * h)
    assert fd == pytest.approx(2.0, rel=1e-6)


def _a2(start_design=None, mass_upper=None, start=None):
    case = load_case('cases/a2_full.toml')
    if start_design is not None:
        case.design = {**case.design, **start_design}
    if mass_upper is not None:
        case.mass_bounds = (case.mass_bounds[0], mass_upper)
    prob = build_problem(case, recorder=None)
    if start is not None:  # the whole design vector, trim unknowns too: the same trim branch
        for n in prob.model.get_design_vars():
            prob.set_val(n, start.get_val(n))
    prob.run_driver()
    return case, prob


#: The best design known for A2 and C-relaxed (docs/studies.md): 1574.806 m at 116.45 m/s, where
#: the level trim holds the cavitator at its 4.5 deg limit; C-active's first stage (A2's problem
#: from the nominal, 1000 iterations) ends there. SLSQP from the nominal with A2's own 200
#: iterations stops short of it on the speed bound (1570.08 m).
BEST_A2 = {
    'cavitator_diameter': 0.04,
    'fin_span': 0.15,
    'fin_root_x': 2.4411543410709178,
    'radius': 0.09055672595140073,
    'length': 4.5,
    'cone_length': 0.45,
    'aft_length': 0.045,
    'speed': 116.45371458862883,
}


@pytest.mark.integration
def test_mass_bound_sensitivity_of_the_full_design_study_equals_re_optimization():
    design = BEST_A2
    case, prob = _a2(start_design=design)
    assert prob.get_val('range')[0] == pytest.approx(1574.806, abs=1e-3)
    s = study_sensitivities(prob, case)
    assert s['kkt_residual'] < 1e-9
    assert 'mass' in s['active']
    mu = s['dD_dmass_upper_m_per_kg']
    assert mu > 1.0 and s['dD_dmass_lower_m_per_kg'] == 0.0
    hi = case.mass_bounds[1]
    h = 0.05
    up = _a2(start_design=design, mass_upper=hi + h, start=prob)[1].get_val('range')[0]
    down = _a2(start_design=design, mass_upper=hi - h, start=prob)[1].get_val('range')[0]
    assert (up - down) / (2 * h) == pytest.approx(mu, rel=1e-3)
