"""A run prints no warning its user cannot act on."""

import warnings

import openmdao.api as om

from scmdao.problem.builder import build_problem
from scmdao.problem.case import load_case


def test_a_c_study_with_random_restart_emits_no_derivatives_warning():
    # C-active without its maneuver and with short stages: the first stage still leaves the
    # turn out, so that the turn trim's unknowns move nothing it sees (OpenMDAO used to warn)
    case = load_case('cases/c_active.toml')
    case.maneuver = None
    case.driver.update(maxiter=10, max_samples=2)
    prob = build_problem(case)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        prob.run_driver()
    assert 'unconstrained' in prob.driver.stage_summary
    derivatives = [w for w in caught if issubclass(w.category, om.DerivativesWarning)]
    assert derivatives == [], [str(w.message) for w in derivatives]
