"""
Exact sparse derivatives of an NLP whose constraints are many copies of a few small functions.

A transcribed optimal control problem repeats one small function per interval (the collocation
residual), per path point (the path constraints) and per end (the end trims). Each copy j of a
block b sees a few local variables ``v_j = A_j x``, a linear function of the decision vector x,
and gives the rows ``g_bj = F_b(v_j, p, d_j)`` of the constraint vector, with per-copy constant
data d_j. Then

- the constraint Jacobian is ``J_Fb(v_j) A_j`` row block by row block, and
- the Hessian of the Lagrangian is ``lam_f H_f + sum_bj A_j^T H_b(v_j, lam_bj) A_j``, where
  ``H_b`` is the Hessian of ``lam_bj^T F_b`` in the local variables.

`BlockDerivatives` differentiates each block once, symbolically and in its few local variables
(a block's Hessian is small and dense-ish), evaluates the local derivatives of all copies with
``Function.map``, and assembles the global nonzeros with two constant sparse matrices computed
once. The local functions are what gets compiled to C (`scmdao.core.compile`): their code does not
depend on the number of copies, so one library serves every grid. The alternative, one SX graph
of the whole NLP differentiated as a whole, repeats the same derivative code in every copy.
"""

import inspect
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from scmdao.core.compile import compiled_from


@dataclass
class Block:
    """
    One family of constraint rows: the copies of a small function.

    Attributes
    ----------
    function : casadi.Function
        ``F(v, p, d)`` -> the block's rows of one copy (SX, dense column output).
    arguments : scipy.sparse matrix
        ``A``, (copies * n_v, n_x): the local variables of copy j are rows
        ``j n_v .. (j + 1) n_v - 1`` of ``A x``.
    data : ndarray
        Constant data of the copies, (n_d, copies).
    rows : slice
        The rows of all copies in g, copy after copy.
    """

    function: ca.Function
    arguments: object
    data: np.ndarray
    rows: slice

    @property
    def copies(self):
        """Number of copies."""
        return self.data.shape[1]


def local_derivatives(function):
    """
    The residual, the Jacobian nonzeros and the Hessian nonzeros of one block function.

    Parameters
    ----------
    function : casadi.Function
        ``F(v, p, d)`` (SX).

    Returns
    -------
    tuple
        ``(jac, hess, jac_sparsity, hess_sparsity)``: ``jac(v, p, d)`` -> the nonzeros of
        dF/dv; ``hess(v, p, d, lam)`` -> the nonzeros of the full (symmetric) Hessian of
        lam^T F in v; and the two sparsities.
    """
    name = function.name()
    v = ca.SX.sym('v', function.size1_in(0))
    p = ca.SX.sym('p', function.size1_in(1))
    d = ca.SX.sym('d', function.size1_in(2))
    lam = ca.SX.sym('lam', function.size1_out(0))
    f = function(v, p, d)
    jac = ca.jacobian(f, v)
    hess = ca.hessian(ca.dot(lam, f), v)[0]
    return (
        ca.Function(f'{name}_jac', [v, p, d], [jac.nz[:]]),
        ca.Function(f'{name}_hess', [v, p, d, lam], [hess.nz[:]]),
        jac.sparsity(),
        hess.sparsity(),
    )


def _segments(block, rows):
    """The CSR segments of rows of a block's A: (start, length) in its indices and data."""
    a = sp.csr_matrix(block.arguments)
    a.sort_indices()
    start = a.indptr[rows]
    return a, start, a.indptr[rows + 1] - start


def _expand(lengths):
    """For pairs with ``lengths`` entries each: the pair of each entry and its place in it."""
    owner = np.repeat(np.arange(lengths.size), lengths)
    return owner, np.arange(owner.size) - np.repeat(np.cumsum(lengths) - lengths, lengths)


def _triplets_jacobian(block, sparsity, n_v, offset):
    """(row, col, local index, coefficient) of every contribution of a block to the Jacobian."""
    r_loc, c_loc = (np.asarray(v, dtype=int) for v in sparsity.get_triplet())
    n_f, nnz = block.function.size1_out(0), sparsity.nnz()
    copy, e = np.repeat(np.arange(block.copies), nnz), np.tile(np.arange(nnz), block.copies)
    a, start, length = _segments(block, copy * n_v + c_loc[e])
    k, within = _expand(length)
    pos = start[k] + within
    return (
        block.rows.start + copy[k] * n_f + r_loc[e[k]],
        a.indices[pos],
        offset + copy[k] * nnz + e[k],
        a.data[pos],
    )


def _triplets_hessian(block, sparsity, n_v, offset):
    """(row, col, local index, coefficient) of every upper-triangle Hessian contribution."""
    r_loc, c_loc = (np.asarray(v, dtype=int) for v in sparsity.get_triplet())
    nnz = sparsity.nnz()
    copy, e = np.repeat(np.arange(block.copies), nnz), np.tile(np.arange(nnz), block.copies)
    a, start_a, len_a = _segments(block, copy * n_v + r_loc[e])
    _, start_b, len_b = _segments(block, copy * n_v + c_loc[e])
    # every pair of an entry of A's row r and one of its row c, for each local nonzero (r, c)
    k, within = _expand(len_a * len_b)
    pos_a, pos_b = start_a[k] + within // len_b[k], start_b[k] + within % len_b[k]
    c1, c2 = a.indices[pos_a], a.indices[pos_b]
    upper = c1 <= c2
    return (
        c1[upper],
        c2[upper],
        (offset + copy[k] * nnz + e[k])[upper],
        (a.data[pos_a] * a.data[pos_b])[upper],
    )


def _assembly(triplets, shape, n_local):
    """The global sparsity (CasADi's column order) and the matrix from local to global nonzeros."""
    row, col, local, coef = (np.concatenate(part) for part in zip(*triplets))
    key = col.astype(np.int64) * shape[0] + row
    unique, where = np.unique(key, return_inverse=True)  # sorted by column, then row
    pattern = ca.Sparsity.triplet(
        shape[0], shape[1], (unique % shape[0]).tolist(), (unique // shape[0]).tolist()
    )
    m = sp.csc_matrix((coef, (where, local)), shape=(unique.size, n_local))
    return pattern, _dm(m)


def _compiled_locals(blocks, name):
    """The blocks' functions and local derivatives compiled, and their sparsities, or None.

    The library is keyed by the block functions and the code of `local_derivatives`: on a
    cache hit nothing is differentiated (the sparsities are kept beside the library).
    """

    def build():
        functions, sparsity = [], {}
        for b in blocks:
            jac, hess, jsp, hsp = local_derivatives(b.function)
            functions += [b.function, jac, hess]
            sparsity[b.function.name()] = [_pattern(jsp), _pattern(hsp)]
        return functions, sparsity

    def check(table, sparsity):
        # what a cache entry must hold for the assembly: both derivatives of every block, and
        # sparsities of their sizes (a sidecar that does not fit is rebuilt, not trusted)
        for b in blocks:
            n = b.function.name()
            jsp, hsp = (_sparsity(s) for s in sparsity[n])
            n_v, n_f = b.function.size1_in(0), b.function.size1_out(0)
            if jsp.shape != (n_f, n_v) or hsp.shape != (n_v, n_v):
                raise ValueError(f'the sparsities of {n} are not of its sizes')
            if table[f'{n}_jac'].nnz_out(0) != jsp.nnz():
                raise ValueError(f'{n}_jac does not return the nonzeros of its sparsity')
            if table[f'{n}_hess'].nnz_out(0) != hsp.nnz():
                raise ValueError(f'{n}_hess does not return the nonzeros of its sparsity')

    return compiled_from(
        [b.function for b in blocks], name, build, tag=_derivation_tag(), check=check
    )


#: The layout of the library's functions and of its sidecar (`_compiled_locals`'s ``build``);
#: change it with that layout, so that an old library is not read the new way.
_LAYOUT_VERSION = '1'


def _derivation_tag():
    """What identifies the code that derives a library's functions from the block functions."""
    try:
        code = inspect.getsource(local_derivatives)
    except OSError:  # installed without sources: the compiled code object instead
        code = local_derivatives.__code__.co_code.hex()
    return f'layout {_LAYOUT_VERSION}\n{code}'


def _pattern(sparsity):
    """A sparsity as JSON-able (rows, columns, column pointers, row indices)."""
    return [sparsity.size1(), sparsity.size2(), sparsity.colind(), sparsity.row()]


def _sparsity(pattern):
    n_rows, n_cols, colind, row = pattern
    return ca.Sparsity(n_rows, n_cols, colind, row)


def _dm(matrix):
    """A scipy sparse matrix as a CasADi DM (from its CSC arrays, without a Python loop)."""
    m = sp.csc_matrix(matrix)
    m.sum_duplicates()  # canonical: sorted row indices, no repeated entries
    pattern = ca.Sparsity(m.shape[0], m.shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(pattern, m.data)


class BlockDerivatives:
    """
    The constraint Jacobian and the Lagrangian Hessian of a block-structured NLP.

    Parameters
    ----------
    blocks : sequence of Block
        The constraint blocks; their rows must cover g.
    n_x, n_p : int
        Sizes of the decision and parameter vectors.
    objective_hessian : scipy.sparse matrix
        The constant Hessian of the objective in x, (n_x, n_x) (a linear or quadratic objective).
    name : str
        Name of the compiled library (its stem; the cache key adds a hash).
    compile : bool
        Compile the local functions to C (`scmdao.core.compile`); else, or without a compiler,
        evaluate them on CasADi's virtual machine.

    Attributes
    ----------
    compiled : bool
        Whether the local functions run compiled.
    jac_g : casadi.Function
        ``(x, p) -> (g, jac_g_x)``, nlpsol's ``jac_g`` option.
    hess_lag : casadi.Function
        ``(x, p, lam_f, lam_g) -> triu_hess_gamma_x_x``, nlpsol's ``hess_lag`` option.
    g_graph : casadi.Function
        ``(x, p) -> g`` on the uncompiled functions (CasADi can differentiate it; ``jac_g``
        gives g from the compiled ones).
    """

    def __init__(self, blocks, n_x, n_p, objective_hessian, name, compile=True):
        n_g = sum(b.rows.stop - b.rows.start for b in blocks)
        found = _compiled_locals(blocks, name) if compile else None
        self.compiled = found is not None
        if found is None:
            local = [(b, *local_derivatives(b.function)) for b in blocks]
        else:
            table, sparsity = found
            local = [
                (
                    b,
                    table[f'{b.function.name()}_jac'],
                    table[f'{b.function.name()}_hess'],
                    *(_sparsity(s) for s in sparsity[b.function.name()]),
                )
                for b in blocks
            ]

        def fn(f):
            return table[f.name()] if found is not None else f

        j_trip, h_trip, j_off, h_off = [], [], 0, 0
        for b, _, _, jsp, hsp in local:
            n_v = b.function.size1_in(0)
            j_trip.append(_triplets_jacobian(b, jsp, n_v, j_off))
            h_trip.append(_triplets_hessian(b, hsp, n_v, h_off))
            j_off += jsp.nnz() * b.copies
            h_off += hsp.nnz() * b.copies
        hf = sp.triu(sp.coo_matrix(objective_hessian)).tocoo()
        h_trip.append((hf.row, hf.col, h_off + np.arange(hf.nnz), np.ones(hf.nnz)))
        j_pattern, j_map = _assembly(j_trip, (n_g, n_x), j_off)
        h_pattern, h_map = _assembly(h_trip, (n_x, n_x), h_off + hf.nnz)

        x, p = ca.MX.sym('x', n_x), ca.MX.sym('p', n_p)
        lam_f, lam_g = ca.MX.sym('lam_f'), ca.MX.sym('lam_g', n_g)
        g, g_graph, jnz, hnz = [], [], [], []
        for b, jac, hess, _, _ in local:
            n_v, n_f, k = b.function.size1_in(0), b.function.size1_out(0), b.copies
            v = ca.reshape(ca.mtimes(_dm(b.arguments), x), n_v, k)
            d = ca.DM(b.data)
            lam = ca.reshape(lam_g[b.rows], n_f, k)
            g.append(ca.vec(fn(b.function).map(k)(v, p, d)))
            g_graph.append(ca.vec(b.function.map(k)(v, p, d)))
            jnz.append(ca.vec(fn(jac).map(k)(v, p, d)))
            hnz.append(ca.vec(fn(hess).map(k)(v, p, d, lam)))
        hnz.append(lam_f * ca.DM(hf.data))
        g = ca.vertcat(*g)
        jac_g = ca.MX(j_pattern, ca.mtimes(j_map, ca.vertcat(*jnz)))
        hess = ca.MX(h_pattern, ca.mtimes(h_map, ca.vertcat(*hnz)))
        #: g on the uncompiled block functions: differentiable by CasADi (a compiled library
        #: has no derivatives), for what nlpsol derives from its oracle
        self.g_graph = ca.Function('g', [x, p], [ca.vertcat(*g_graph)], ['x', 'p'], ['g'])
        self.jac_g = ca.Function('jac_g', [x, p], [g, jac_g], ['x', 'p'], ['g', 'jac_g_x'])
        self.hess_lag = ca.Function(
            'hess_lag',
            [x, p, lam_f, lam_g],
            [hess],
            ['x', 'p', 'lam_f', 'lam_g'],
            ['triu_hess_gamma_x_x'],
        )
