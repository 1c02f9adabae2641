"""
The block-structured derivatives (`scmdao.core.block_nlp`) and the compile cache
(`scmdao.core.compile`), on a small analytic NLP: a chain of copies of one nonlinear function
whose arguments overlap (each copy sees two neighbouring entries of x and a shared one), so the
Hessian sums contributions of several copies. The assembled Jacobian and Hessian must equal
CasADi's derivatives of the same NLP written as one graph, compiled or not, and a compiled
library must be built once and then loaded from the cache.
"""

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp

from scmdao.core import compile as cc
from scmdao.core.block_nlp import Block, BlockDerivatives

N = 6  # copies; x = (z_0 .. z_N, s): N + 2 entries


def _problem():
    v, p, d = ca.SX.sym('v', 3), ca.SX.sym('p', 2), ca.SX.sym('d', 1)
    # rows of one copy: nonlinear in all three local variables, with data and parameters
    f = ca.Function(
        'link',
        [v, p, d],
        [ca.vertcat(ca.sin(v[0]) * v[1] ** 2 + p[0] * v[2], ca.exp(d * v[1]) - p[1] * v[0] * v[2])],
    )
    rows, cols, vals = [], [], []
    for j in range(N):
        # local (z_j, z_{j+1}, s), with scales 2, 1 and 0.5
        for k, (col, coef) in enumerate(((j, 2.0), (j + 1, 1.0), (N + 1, 0.5))):
            rows.append(3 * j + k)
            cols.append(col)
            vals.append(coef)
    a = sp.csr_matrix((vals, (rows, cols)), shape=(3 * N, N + 2))
    data = np.linspace(0.1, 0.6, N)[None, :]
    return Block(f, a, data, slice(0, 2 * N)), f, a, data


def _whole_graph(f, a, data):
    x, p = ca.SX.sym('x', N + 2), ca.SX.sym('p', 2)
    vloc = ca.reshape(ca.mtimes(ca.DM(a), x), 3, N)
    g = ca.vertcat(*[f(vloc[:, j], p, data[0, j]) for j in range(N)])
    obj = x[N + 1] + 0.3 * ca.sumsqr(x[: N + 1])
    lam_f, lam_g = ca.SX.sym('lf'), ca.SX.sym('lg', g.shape[0])
    hess = ca.triu(ca.hessian(lam_f * obj + ca.dot(lam_g, g), x)[0])
    objective_hessian = ca.Function('h', [x], [ca.hessian(obj, x)[0]])(0.0).sparse()
    return (
        ca.Function('whole_jac', [x, p], [g, ca.jacobian(g, x)]),
        ca.Function('whole_hess', [x, p, lam_f, lam_g], [hess]),
        objective_hessian,
    )


@pytest.mark.parametrize('compiled', [False, True])
def test_assembled_derivatives_equal_the_whole_graph(compiled, tmp_path, monkeypatch):
    monkeypatch.setenv('SCMDAO_CACHE_DIR', str(tmp_path))
    block, f, a, data = _problem()
    jac, hess, hf = _whole_graph(f, a, data)
    der = BlockDerivatives([block], N + 2, 2, hf, 'test_link', compile=compiled)
    if compiled and cc.compiler() is None:
        pytest.skip('no C compiler on this machine')
    assert der.compiled is compiled
    rng = np.random.default_rng(3)
    for _ in range(3):
        x, p = rng.normal(size=N + 2), rng.normal(size=2)
        lf, lg = rng.normal(), rng.normal(size=2 * N)
        g_ref, j_ref = jac(x, p)
        g, j = der.jac_g(x, p)
        np.testing.assert_allclose(np.asarray(g), np.asarray(g_ref), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(ca.DM(j).full(), ca.DM(j_ref).full(), rtol=1e-12, atol=1e-12)
        h = ca.DM(der.hess_lag(x, p, lf, lg)).full()
        np.testing.assert_allclose(h, ca.DM(hess(x, p, lf, lg)).full(), rtol=1e-12, atol=1e-12)
        # only the upper triangle is stored, and it holds the shared entry's sum of copies
        assert np.all(np.tril(h, -1) == 0.0)


def test_compiled_library_is_cached_and_keyed_by_the_functions(tmp_path, monkeypatch):
    if cc.compiler() is None:
        pytest.skip('no C compiler on this machine')
    monkeypatch.setenv('SCMDAO_CACHE_DIR', str(tmp_path))
    x = ca.SX.sym('x')
    square = ca.Function('square', [x], [x**2 + 1])
    first = cc.compiled([square], 'test_cache')
    libs = sorted(tmp_path.glob('test_cache_*.so'))
    assert len(libs) == 1 and float(first['square'](3.0)) == 10.0
    stamp = libs[0].stat().st_mtime_ns
    # the same functions again: loaded, not rebuilt
    again = cc.compiled([ca.Function('square', [x], [x**2 + 1])], 'test_cache')
    assert float(again['square'](2.0)) == 5.0
    assert sorted(tmp_path.glob('test_cache_*.so')) == libs
    assert libs[0].stat().st_mtime_ns == stamp
    # other functions of the same name: another key, another library
    cc.compiled([ca.Function('square', [x], [x**2 + 2])], 'test_cache')
    assert len(list(tmp_path.glob('test_cache_*.so'))) == 2


def test_without_a_compiler_it_says_so_once_and_falls_back(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv('SCMDAO_CACHE_DIR', str(tmp_path))
    monkeypatch.setattr(cc, 'compiler', lambda name=None: None)
    monkeypatch.setattr(cc, '_said', set())
    block, f, a, data = _problem()
    _, _, hf = _whole_graph(f, a, data)
    der = BlockDerivatives([block], N + 2, 2, hf, 'test_link', compile=True)
    BlockDerivatives([block], N + 2, 2, hf, 'test_link', compile=True)
    assert not der.compiled
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'no C compiler' in err[0]
    assert not list(tmp_path.iterdir())
