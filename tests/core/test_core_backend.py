"""
The float / CasADi backend (`scmdao.core.backend`) and the CasADi component base
(`scmdao.core.casadi_component`), tested directly: each function gives the same value on floats,
on numpy arrays and through a CasADi SX graph, against numpy's own functions and closed forms;
the component declares exactly the nonzero partials and they match finite differences.
"""

import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import openmdao.api as om  # noqa: E402
import pytest  # noqa: E402

from scmdao.core import backend as bk  # noqa: E402
from scmdao.core.casadi_component import CasadiExplicitComponent  # noqa: E402
from tests.partials import check_component_partials  # noqa: E402

X = np.array([-2.3, -0.4, 0.0, 0.7, 1.9])
UNARY = {
    'sqrt': (bk.sqrt, np.sqrt, np.abs(X) + 0.1),
    'sin': (bk.sin, np.sin, X),
    'cos': (bk.cos, np.cos, X),
    'tan': (bk.tan, np.tan, X / 2),
    'atan': (bk.atan, np.arctan, X),
    'asin': (bk.asin, np.arcsin, X / 3),
    'exp': (bk.exp, np.exp, X),
    'log': (bk.log, np.log, np.abs(X) + 0.1),
    'log1p': (bk.log1p, np.log1p, np.abs(X)),
    'fabs': (bk.fabs, np.abs, X),
}


def _through_casadi(fun, *args):
    """Evaluate fun on SX symbols, then the resulting CasADi function on the numbers."""
    syms = [ca.SX.sym(f'a{k}') for k in range(len(args))]
    f = ca.Function('f', syms, [fun(*syms)])
    return np.array([float(f(*vals)) for vals in zip(*np.broadcast_arrays(*args))])


@pytest.mark.parametrize('name', sorted(UNARY))
def test_unary_functions_agree_on_floats_arrays_and_symbols(name):
    ours, ref, x = UNARY[name]
    assert np.array_equal(ours(x), ref(x))
    assert ours(float(x[1])) == ref(float(x[1]))
    assert np.allclose(_through_casadi(ours, x), ref(x), rtol=1e-14, atol=0)


def test_binary_functions_and_selection():
    a, b = X, X[::-1]
    for ours, ref in ((bk.atan2, np.arctan2), (bk.fmax, np.maximum), (bk.fmin, np.minimum)):
        assert np.array_equal(ours(a, b), ref(a, b))
        assert np.allclose(_through_casadi(ours, a, b), ref(a, b), rtol=1e-14, atol=0)
    assert np.array_equal(bk.if_else(a > b, a, b), np.maximum(a, b))
    assert np.allclose(
        _through_casadi(lambda p, q: bk.if_else(p > q, p, q), a, b), np.maximum(a, b)
    )


def test_is_symbolic_looks_into_tuples_one_level():
    s = ca.SX.sym('s')
    assert bk.is_symbolic(1.0, s) and bk.is_symbolic((1.0, s)) and bk.is_symbolic([s])
    assert bk.is_symbolic(ca.MX.sym('m'))
    assert not bk.is_symbolic(1.0, np.ones(3), (1.0, 2.0)) and not bk.is_symbolic(((s,),))


def test_smooth_functions_meet_their_documented_bounds():
    w = 0.01
    x = np.linspace(-1.0, 1.0, 2001)
    sp = bk.softplus(x, w)
    # the error against max(x, 0) is at most w ln 2, at x = 0, and decays like w exp(-|x| / w)
    err = sp - np.maximum(x, 0.0)
    assert np.all(err >= 0) and err.max() == pytest.approx(w * np.log(2.0), rel=1e-12)
    assert np.allclose(err, w * np.log1p(np.exp(-np.abs(x) / w)), rtol=1e-12, atol=1e-16)
    assert np.isfinite(bk.softplus(1e4, 1e-3)) and bk.softplus(-1e4, 1e-3) == 0.0  # no overflow
    sa = bk.smooth_abs(x, w)
    assert bk.smooth_abs(0.0, w) == 0.0 and np.all(np.abs(x) - sa <= w + 1e-15)
    sc = bk.smooth_clip(x, -0.5, 0.5, w)
    assert np.all(np.diff(sc) >= 0)  # monotone (flat to rounding far from the limits)
    assert sc[0] == pytest.approx(-0.5, abs=1e-12) and sc[-1] == pytest.approx(0.5, abs=1e-12)
    assert bk.smooth_clip(0.0, -0.5, 0.5, w) == pytest.approx(0.0, abs=1e-15)
    for f in (
        lambda v: bk.softplus(v, w),
        lambda v: bk.smooth_abs(v, w),
        lambda v: bk.smooth_clip(v, -0.5, 0.5, w),
    ):
        assert np.allclose(_through_casadi(f, x[::50]), f(x[::50]), rtol=1e-13, atol=1e-15)


def test_vector_algebra_against_numpy(rng):
    a, b = rng.normal(size=3), rng.normal(size=3)
    m, n = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    ta, tb = tuple(a), tuple(b)
    tm, tn = tuple(map(tuple, m)), tuple(map(tuple, n))
    assert bk.vec(1, 2, 3) == (1, 2, 3)
    assert np.allclose(bk.add(ta, tb, ta), 2 * a + b)
    assert np.allclose(bk.sub(ta, tb), a - b) and np.allclose(bk.scale(2.5, ta), 2.5 * a)
    assert bk.dot(ta, tb) == pytest.approx(a @ b) and bk.norm(ta) == pytest.approx(
        np.linalg.norm(a)
    )
    assert np.allclose(bk.cross(ta, tb), np.cross(a, b))
    assert np.allclose(bk.matvec(tm, ta), m @ a) and np.allclose(bk.transpose(tm), m.T)
    assert np.allclose(bk.matmul(tm, tn), m @ n)
    # the same on symbols: a x b is orthogonal to a and b for any a, b
    s, t = ca.SX.sym('s', 3), ca.SX.sym('t', 3)
    c = bk.cross(tuple(s[k] for k in range(3)), tuple(t[k] for k in range(3)))
    f = ca.Function('f', [s, t], [bk.dot(c, tuple(s[k] for k in range(3)))])
    assert abs(float(f(a, b))) < 1e-14


class _Toy(CasadiExplicitComponent):
    """y = (a_0 b, a_1^2, sin(a_0) + b) and z = a_1 b: a sparse Jacobian with known nonzeros."""

    def setup(self):
        self.add_input('a', val=np.array([0.3, -1.2]), units='m', desc='two lengths')
        self.add_input('b', val=2.0, units='m', desc='a length')
        self.add_output('y', shape=3, units='m**2', desc='three products')
        self.add_output('z', units='m**2', desc='one product')

    def casadi_outputs(self, inputs):
        a, b = inputs['a'], inputs['b']
        return {'y': ca.vertcat(a[0] * b, a[1] ** 2, ca.sin(a[0]) + b), 'z': a[1] * b}


class _Incomplete(_Toy):
    def casadi_outputs(self, inputs):
        return {'y': ca.vertcat(inputs['a'], inputs['b'])}


def _problem(comp):
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', comp, promotes=['*'])
    p.setup()
    return p


def test_component_values_and_exact_sparsity():
    p = _problem(_Toy())
    p.run_model()
    a, b = np.array([0.3, -1.2]), 2.0
    assert np.allclose(p.get_val('y'), [a[0] * b, a[1] ** 2, np.sin(a[0]) + b], rtol=1e-15)
    assert p.get_val('z')[0] == pytest.approx(a[1] * b, rel=1e-15)
    # exactly the structural nonzeros are declared: the analytic Jacobian is zero elsewhere,
    # and non-zero (at this point) on every structural nonzero
    data = p.check_partials(method='fd', out_stream=None)['c']
    expected = {
        ('y', 'a'): [[1, 0], [0, 1], [1, 0]],
        ('y', 'b'): [[1], [0], [1]],
        ('z', 'a'): [[0, 1]],
        ('z', 'b'): [[1]],
    }
    for (of, wrt), pattern in expected.items():
        assert np.array_equal(data[of, wrt]['J_fwd'] != 0, np.array(pattern, bool)), (of, wrt)
    nnz = p.model.c._ca_jac.sparsity_out(0).nnz()
    assert nnz == sum(np.sum(v) for v in expected.values()) == 7


def test_component_partials_match_finite_differences():
    check_component_partials(_Toy(), {'a': [0.8, 0.5], 'b': -1.5}, atol=1e-8, rtol=1e-7)


def test_component_refuses_missing_outputs_and_non_finite_inputs():
    with pytest.raises(RuntimeError, match=r"did not return \['z'\]"):
        _problem(_Incomplete()).final_setup()
    p = _problem(_Toy())
    p.set_val('b', np.nan)
    with pytest.raises(om.AnalysisError, match=r"non-finite input\(s\) \['b'\]"):
        p.run_model()
