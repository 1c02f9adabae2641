"""
The maneuver NLP's block derivatives (`scmdao.maneuver.blocks`, `scmdao.core.block_nlp`) against
the whole-graph transcription: the same g, constraint Jacobian and Lagrangian Hessian at a
perturbed point, and the same solution (T and the envelope derivatives dT*/dp), whether the
blocks run compiled or on CasADi's virtual machine.
"""

import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from scmdao.geometry.design import make_design  # noqa: E402
from scmdao.maneuver.transcription import PARAMETER_NAMES, ManeuverNLP  # noqa: E402
from scmdao.trim.solve import trim  # noqa: E402


def _start(nlp, d):
    chi = np.deg2rad(40.0)
    level = trim(d, limits=nlp.limits.controls).vector
    turn = trim(d, load_factor=1.5, limits=nlp.limits.controls).vector
    return nlp.parameters(d.as_dict(), chi), nlp.initial_guess(level, turn, d.speed, chi)


@pytest.fixture(scope='module')
def expanded():
    return ManeuverNLP(10, derivatives='expanded')


@pytest.mark.parametrize(
    'derivatives', [pytest.param('mapped', marks=pytest.mark.integration), 'compiled']
)
def test_block_derivatives_equal_the_whole_graph(derivatives):
    nlp = ManeuverNLP(6, derivatives=derivatives)
    ref = ManeuverNLP(6, derivatives='expanded')
    p, x0 = _start(ref, make_design({'fin_span': 0.09}))
    x = x0 * (1.0 + 0.02 * np.random.default_rng(0).standard_normal(x0.size))
    lam_g = np.random.default_rng(1).standard_normal(ref.n_constraints)
    g_ref, j_ref = ref._cold.get_function('nlp_jac_g')(x, p)
    g, j = nlp._cold.get_function('nlp_jac_g')(x, p)
    np.testing.assert_allclose(np.asarray(g), np.asarray(g_ref), rtol=1e-12, atol=1e-12)
    j, j_ref = ca.DM(j).full(), ca.DM(j_ref).full()
    np.testing.assert_allclose(j, j_ref, rtol=1e-10, atol=1e-10 * np.abs(j_ref).max())
    h = ca.DM(nlp._cold.get_function('nlp_hess_l')(x, p, 0.7, lam_g)).full()
    h_ref = ca.DM(ref._cold.get_function('nlp_hess_l')(x, p, 0.7, lam_g)).full()
    np.testing.assert_allclose(h, h_ref, rtol=1e-9, atol=1e-12 * np.abs(h_ref).max())
    # the objective's curvature (the control smoothing, 0.7 x 2 x 1e-5 / 6 = 2.3e-6 on the
    # controls' diagonal) is part of it: far above the tolerance of 3e-8
    u = nlp.layout.controls.start
    assert abs(h[u, u] - ca.DM(ref._cold.get_function('nlp_hess_l')(x, p, 0.0, lam_g))[u, u]) > 1e-6


def test_compiled_solve_equals_the_whole_graph(expanded):
    nlp = ManeuverNLP(10, derivatives='compiled')
    p, x0 = _start(expanded, make_design({}))
    a, b = expanded.solve(p, x0), nlp.solve(p, x0)
    assert a.success and b.success
    assert b.time == pytest.approx(a.time, rel=1e-9)
    for k in PARAMETER_NAMES:
        scale = max(abs(v) for v in a.sensitivity.values()) * 1e-6
        assert b.sensitivity[k] == pytest.approx(a.sensitivity[k], rel=1e-6, abs=scale), k
