"""
Experiment: what bounds the cost of a maneuver solve, and two routes around IPOPT + MUMPS tried.

Issue 14 asks for at most 5 ms per IPOPT iteration, a 0.5 s cold solve and a warm re-solve of at
most 0.15 of a cold one. This script measures, on the nominal design (N = 40, 40 deg), from one
run:

1. **The floor of one IPOPT iteration.** MUMPS's own timers (``mumps_print_level 2``, read from
   the solver's standard output): how many factorizations and solves IPOPT asks for per
   iteration, and what one of each costs; plus the function evaluations from nlpsol's
   statistics. One factorization, one solve and one evaluation of every function is what no
   iteration can go below with this linear solver and these derivatives. (MUMPS prints its times
   to 0.1 ms.)
2. **The conditioning at the optimum**, which decides whether a Newton method on the KKT
   conditions with the active set held (the step of an active-set SQP solver, which would use a
   warm start better than an interior-point method) can converge in a few steps: the active
   rows, the rank of their Jacobian, the eigenvalues of the Hessian of the Lagrangian reduced to
   the null space of the active Jacobian; then that Newton method itself (full steps, IPOPT's
   small regularization), at the same design from the solution and for V + 1 % from the
   package's predictor, once with every active row and once with a linearly independent subset
   of them (column-pivoted QR), as an active-set solver would keep its working set.
3. **FATROP** (the structure-exploiting interior-point solver in CasADi's wheel) on the same NLP
   written stage-wise: stage k holds the node state y_k, T and (0 < k < N) the previous
   interval's control as states, and the interval's control and midpoint state y_m as controls;
   the midpoint rule becomes the gap-closing constraint y_{k+1} = 2 y_m - y_k, with
   f(2 (y_m - y_k) / h_k, y_m, u_k) = 0 as a stage equality, and T_{k+1} = T_k, u_prev,k+1 = u_k
   are gap-closing too. It is the same NLP: the package's variables plus the midpoint states and
   the copies of T and of the controls, the package's rows plus those gap-closing rows. Solved
   cold from the package's first guess and from the IPOPT solution's primal point (its
   multipliers are not carried over: the stage-wise rows are not the package's rows); and IPOPT
   with FATROP's barrier strategy (monotone) for comparison.

Result on this machine: docs/model.md 12.7 ("What bounds an iteration").

Run:  .venv/bin/python benchmarks/maneuver_floor.py
"""

import gc
import os
import re
import tempfile
import time
from contextlib import contextmanager

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla
from warm_predictor import (  # the same held active set
    as_sparse,
    full_hessian,
    held_active_set,
    kkt_matrix,
)

from scmdao.dynamics.states import N_CONTROLS, N_STATES
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import make_design
from scmdao.maneuver.collocation import interval_function
from scmdao.maneuver.end_trims import final_heading_row, trim_rows
from scmdao.maneuver.objective import CONTROL_SMOOTHING
from scmdao.maneuver.path_grid import path_bounds, path_function, path_rows
from scmdao.maneuver.scaling import TIME_SCALE, U_SCALE, Y_SCALE
from scmdao.maneuver.transcription import PARAMETER_NAMES, ManeuverNLP
from scmdao.trim.solve import trim

# gfortran (MUMPS's printing) writes its standard output unbuffered, so that what a solve prints
# is in the captured file when the solve returns; read when IPOPT's plugin first loads MUMPS
os.environ.setdefault('GFORTRAN_UNBUFFERED_PRECONNECTED', 'y')

CHI = np.deg2rad(40.0)


@contextmanager
def captured_stdout(path):
    """Send the process's file descriptor 1 (where MUMPS's Fortran prints) to ``path``."""
    fd = os.dup(1)
    with open(path, 'w') as f:
        os.dup2(f.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(fd, 1)
            os.close(fd)


# ------------------------------------------------------------------------------------------------
def iteration_floor(design):
    """Part 1: factorizations and solves per IPOPT iteration, from MUMPS's own timers."""
    plain = ManeuverNLP()
    p = plain.parameters(design.as_dict(), CHI)
    level, turn = trim(design).vector, trim(design, load_factor=1.5).vector
    x0 = plain.initial_guess(level, turn, design.speed, CHI)
    plain.solve(p, x0)  # first call
    cold = plain.solve(p, x0)
    stats = plain._cold.stats()
    fun = {k: stats.get(f't_wall_nlp_{k}', 0.0) for k in ('f', 'g', 'grad_f', 'jac_g', 'hess_l')}
    counts = {k: stats.get(f'n_call_nlp_{k}', 0) for k in fun}
    verbose = ManeuverNLP(ipopt_options={'mumps_print_level': 2})
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, 'mumps.txt')
        with captured_stdout(log):
            again = verbose.solve(p, x0)
            del verbose  # MUMPS prints when its instance goes, too
            gc.collect()
        text = open(log).read()
    fact = [float(v) for v in re.findall(r'Elapsed time in factorization driver\s*=\s*(\S+)', text)]
    solve = [float(v) for v in re.findall(r'Elapsed time in solve driver\s*=\s*(\S+)', text)]
    size = re.search(r'JOB, N, NNZ =\s+1\s+(\d+)\s+(\d+)', text)
    entries = re.findall(r'Number of entries in factors\s*=\s*(\d+)', text)
    if not (fact and solve and size and entries):
        raise RuntimeError("MUMPS's statistics were not found in its output")
    it = cold.iterations
    print('\n1. One IPOPT iteration on the nominal (cold solve, one start)')
    print(f'   {it} iterations, {cold.solve_time:.3f} s: {1e3 * cold.solve_time / it:.2f} ms each')
    print(
        f'   KKT matrix: {size.group(1)} rows, {size.group(2)} nonzeros; '
        f'{int(np.median([int(e) for e in entries]))} entries in the factors (median)'
    )
    print(
        f'   MUMPS (the same solve, printing): {len(fact)} factorizations '
        f'({len(fact) / again.iterations:.2f} per iteration), {1e3 * np.mean(fact):.2f} ms each; '
        f'{len(solve)} solves ({len(solve) / again.iterations:.2f} per iteration), '
        f'{1e3 * np.mean(solve):.2f} ms each'
    )
    per_eval = {k: 1e3 * fun[k] / max(counts[k], 1) for k in fun}
    print(
        '   one evaluation of each function (ms): '
        + ', '.join(f'{k} {v:.2f}' for k, v in per_eval.items())
    )
    floor = 1e3 * (np.mean(fact) + np.mean(solve)) + sum(per_eval.values())
    print(
        f'   floor: one factorization + one solve + one of each function = {floor:.2f} ms '
        f'per iteration (target 5 ms); a 0.5 s cold solve at this floor allows '
        f'{int(500 / floor)} iterations'
    )
    return plain, p, x0, cold


# ------------------------------------------------------------------------------------------------
def active_rows(nlp, result):
    """The held active set of an IPOPT solution (warm_predictor's rule): ``(rows, free)``."""
    return held_active_set(*result.multipliers, nlp._lbg, nlp._ubg, nlp._lbx, nlp._ubx)


def conditioning(nlp, result):
    """Part 2: the active set, its Jacobian's rank and the reduced Hessian at the optimum."""
    rows, free = active_rows(nlp, result)
    x, p, lam_g = result.vector, result.parameters, result.multipliers[1]
    g = np.asarray(nlp._cold.get_function('nlp_g')(x, p)).ravel()
    lbg, ubg = nlp._lbg, nlp._ubg
    jac = as_sparse(nlp._cold.get_function('nlp_jac_g')(x, p)[1])
    upper = as_sparse(nlp._cold.get_function('nlp_hess_l')(x, p, 1.0, lam_g))
    w = full_hessian(upper)[free][:, free].toarray()
    _, s, vt = np.linalg.svd(jac[rows][:, free].toarray())
    rank = int(np.sum(s > 1e-8 * s[0]))
    z = vt[rank:].T
    ev = np.linalg.eigvalsh(z.T @ w @ z)
    active = np.zeros(lbg.size, bool)
    active[rows] = lbg[rows] < ubg[rows]
    near = (lbg < ubg) & ~active & ((g - lbg < 1e-5) | (ubg - g < 1e-5))
    n_c, r0 = len(nlp.path), nlp.rows['path'].start
    per = active[r0 : r0 + n_c * nlp._n_points].reshape(-1, n_c).sum(axis=0)
    print('\n2. The KKT conditions at the nominal optimum')
    print(
        '   active path rows per constraint: '
        + ', '.join(f'{c.name} {k}' for c, k in zip(nlp.path, per) if k)
    )
    print(
        f'   {rows.size} active rows ({int(np.sum(lbg == ubg))} equalities) on {free.size} free '
        f'variables; rank of their Jacobian {rank} ({rows.size - rank} dependent rows); '
        f'{int(near.sum())} more rows within 1e-5 of a bound with a multiplier ~ 0'
    )
    print(
        f'   reduced Hessian ({z.shape[1]} directions): smallest eigenvalues '
        + ', '.join(f'{v:.1e}' for v in ev[:4])
        + f'; largest {ev[-1]:.2f}'
    )


def independent(jac, rows, free):
    """A linearly independent subset of ``rows`` (column-pivoted QR of their Jacobian)."""
    a = jac[rows][:, free].toarray().T
    _, r, order = scipy.linalg.qr(a, mode='economic', pivoting=True)
    d = np.abs(np.diag(r))
    return np.sort(rows[order[: int(np.sum(d > 1e-9 * d[0]))]])


def newton_resolve(nlp, result, p_new, label, start, max_iter=8):
    """Part 2: Newton's method on the KKT conditions with the active set of ``result`` held."""
    rows, free = active_rows(nlp, result)
    grad = nlp._cold.get_function('nlp_grad_f')
    jac_g = nlp._cold.get_function('nlp_jac_g')
    hess = nlp._cold.get_function('nlp_hess_l')
    jac0 = as_sparse(jac_g(result.vector, result.parameters)[1])
    subsets = (('every active row', rows), ('an independent subset', independent(jac0, rows, free)))
    for name, working in subsets:
        history = _newton(nlp, result, p_new, start, working, free, (grad, jac_g, hess), max_iter)
        print(
            f'   Newton, active set held, {label}, {name} ({working.size} rows): residual '
            + ' -> '.join(f'{r:.1e}' for r in history)
        )


def _newton(nlp, result, p_new, start, rows, free, functions, max_iter):
    """Full Newton steps on the KKT conditions of the rows ``rows``; the residual history."""
    grad, jac_g, hess = functions
    lbg, ubg = nlp._lbg, nlp._ubg
    lam = np.zeros_like(lbg)
    lam[rows] = result.multipliers[1][rows]
    target = np.where(lam > 0, ubg, lbg)[rows]
    # the variables not free stay where the solution holds them (a bound)
    x = result.vector.copy()
    x[free] = start[free]
    history = []
    for _ in range(max_iter):
        g, jac = jac_g(x, p_new)
        jac = as_sparse(jac)
        rx = np.asarray(grad(x, p_new)[1]).ravel() + jac.T @ lam
        rg = np.asarray(g).ravel()[rows] - target
        history.append(max(np.abs(rx[free]).max(), np.abs(rg).max()))
        if history[-1] < 1e-10 or not np.isfinite(history[-1]):
            break
        kkt = kkt_matrix(jac, as_sparse(hess(x, p_new, 1.0, lam)), rows, free)
        step = spla.spsolve(kkt, -np.concatenate([rx[free], rg]))
        x[free] += step[: free.size]
        lam[rows] += step[free.size :]
    return history


# ------------------------------------------------------------------------------------------------
def stagewise_nlp(nlp):
    """Part 3: the NLP in FATROP's stage-wise form, and the map from the package's vector."""
    # this mirrors the default transcription: midpoint rule, path rows at nodes and midpoints,
    # the default control smoothing
    if not nlp.path_at_nodes:
        raise ValueError('the stage-wise form is written for path_at_nodes=True')
    n, layout, fractions = nlp.intervals, nlp.layout, np.diff(nlp.nodes)
    p = ca.SX.sym('p', len(PARAMETER_NAMES))
    veh = Vehicle({k: p[i] for i, k in enumerate(PARAMETER_NAMES[:-1])}, env=nlp.env, opts=nlp.opts)
    speed, chi = p[PARAMETER_NAMES.index('speed')], p[-1]
    interval = interval_function(veh, p, 'midpoint')
    path = path_function(veh, p, speed, nlp.limits)
    p_lo, p_hi = path_bounds(nlp.path, 1)
    lbx0, ubx0 = nlp._lbx, nlp._ubx
    u_lo, u_hi = lbx0[layout.controls][:N_CONTROLS], ubx0[layout.controls][:N_CONTROLS]
    sym = ca.SX.sym
    ys = [sym(f'y{k}', N_STATES) for k in range(n + 1)]
    ts = [sym(f'T{k}') for k in range(n + 1)]
    # the previous interval's control, for the smoothing term (none at the first and last stage)
    prev = [None] + [sym(f'u_prev{k}', N_CONTROLS) for k in range(1, n)] + [None]
    us = [sym(f'u{k}', N_CONTROLS) for k in range(n)]
    ym = [sym(f'y_mid{k}', N_STATES) for k in range(n)]
    u_start, u_end = sym('u_start', N_CONTROLS), sym('u_end', N_CONTROLS)
    xs, lbx, ubx, gs, lbg, ubg, nx, nu, ng = [], [], [], [], [], [], [], [], []

    def var(v, lo, hi):
        xs.append(v)
        lbx.append(np.broadcast_to(lo, v.shape[0]))
        ubx.append(np.broadcast_to(hi, v.shape[0]))

    def row(e, lo=0.0, hi=0.0):
        gs.append(e)
        lbg.append(np.broadcast_to(lo, e.shape[0]))
        ubg.append(np.broadcast_to(hi, e.shape[0]))
        return e.shape[0]

    def path_at(y):
        return row(path_rows(path, [y * Y_SCALE], p, nlp.path), p_lo, p_hi)

    f = ts[0]
    for k in range(n + 1):
        states = [ys[k], ts[k]] + ([prev[k]] if prev[k] is not None else [])
        var(
            ys[k],
            lbx0[layout.states][N_STATES * k : N_STATES * (k + 1)],
            ubx0[layout.states][N_STATES * k : N_STATES * (k + 1)],
        )
        var(
            ts[k], lbx0[layout.time] if k == 0 else -np.inf, ubx0[layout.time] if k == 0 else np.inf
        )
        if prev[k] is not None:
            var(prev[k], -np.inf, np.inf)
        nx.append(sum(s.shape[0] for s in states))
        if k == n:
            var(u_end, u_lo, u_hi)
            nu.append(N_CONTROLS)
            ng.append(
                path_at(ys[n])
                + row(trim_rows(veh, speed, ys[n] * Y_SCALE, u_end * U_SCALE, chi))
                + row(final_heading_row(ys[n] * Y_SCALE, chi))
            )
            break
        var(us[k], u_lo, u_hi)
        var(ym[k], -np.inf, np.inf)
        if k == 0:
            var(u_start, u_lo, u_hi)
        nu.append(N_CONTROLS + N_STATES + (N_CONTROLS if k == 0 else 0))
        # gap closing, +I on the next stage's states
        row(ys[k + 1] - (2 * ym[k] - ys[k]))
        row(ts[k + 1] - ts[k])
        if prev[k + 1] is not None:
            row(prev[k + 1] - us[k])
        y_end = (2 * ym[k] - ys[k]) * Y_SCALE
        h = ts[k] * TIME_SCALE * fractions[k]
        rows = row(interval(ys[k] * Y_SCALE, y_end, us[k] * U_SCALE, h, p))
        rows += path_at(ys[k]) + path_at(ym[k])
        if k == 0:
            rows += row(trim_rows(veh, speed, ys[0] * Y_SCALE, u_start * U_SCALE, 0.0))
        ng.append(rows)
        if k:
            f = f + CONTROL_SMOOTHING * ca.sumsqr(us[k] - prev[k]) / n
    problem = {'x': ca.vertcat(*xs), 'p': p, 'f': f, 'g': ca.vertcat(*gs)}
    bounds = {
        k: np.concatenate(v).astype(float)
        for k, v in (('lbx', lbx), ('ubx', ubx), ('lbg', lbg), ('ubg', ubg))
    }
    structure = {'structure_detection': 'manual', 'N': n, 'nx': nx, 'nu': nu, 'ng': ng}

    def to_stagewise(x):
        d = layout.unpack(x)
        y, u = d.states / Y_SCALE[:, None], d.controls / U_SCALE[:, None]
        parts = []
        for k in range(n + 1):
            parts += [y[:, k], [d.time / TIME_SCALE]] + ([u[:, k - 1]] if 0 < k < n else [])
            if k < n:
                parts += [u[:, k], (y[:, k] + y[:, k + 1]) / 2]
                parts += [d.start_controls / U_SCALE] if k == 0 else []
        parts.append(d.end_controls / U_SCALE)
        return np.concatenate([np.ravel(v) for v in parts])

    return problem, bounds, structure, to_stagewise


def fatrop(nlp, p, x0, cold):
    """Part 3: FATROP on the stage-wise NLP, cold and from the IPOPT solution."""
    problem, bounds, structure, to_stagewise = stagewise_nlp(nlp)
    print('\n3. FATROP on the stage-wise NLP')
    print(
        f'   {problem["x"].shape[0]} variables, {problem["g"].shape[0]} rows, '
        f'N = {structure["N"]}, '
        f'nx = {structure["nx"][0]}/{structure["nx"][1]}, nu = {structure["nu"][0]}/'
        f'{structure["nu"][1]}/{structure["nu"][-1]} (first/inner/last stage)'
    )
    base = {'tol': 1e-8, 'print_level': 0, 'max_iter': 500}
    starts = {
        'cold, the n = 1.5 guess': (x0, {}),
        "from the IPOPT solution's primal point": (
            cold.vector,
            {'mu_init': 1e-6, 'bound_push': 1e-9, 'bound_frac': 1e-9},
        ),
    }
    for label, (start, extra) in starts.items():
        solver = ca.nlpsol(
            'stagewise',
            'fatrop',
            problem,
            dict(structure, expand=True, print_time=False, fatrop=dict(base, **extra)),
        )
        t0 = time.perf_counter()
        with captured_stdout(os.devnull):
            sol = solver(x0=to_stagewise(start), p=p, **bounds)
        wall = time.perf_counter() - t0
        st = solver.stats()
        t = float(sol['x'][N_STATES]) * TIME_SCALE  # stage 0: y_0, then T
        s = st['fatrop']
        print(
            f'   {label}: {"converged" if st["success"] else "not converged"} '
            f'(FATROP flag {s["return_flag"]}), {st["iter_count"]} iterations, {wall:.2f} s '
            f'(search directions {1e3 * s["compute_sd_time"] / st["iter_count"]:.2f} ms per '
            f"iteration); T = {t:.6f} s against IPOPT's "
            f'{cold.time:.6f} s ({t / cold.time - 1:+.1e})'
        )


def monotone_ipopt(p, x0, cold):
    """Part 3: IPOPT with FATROP's barrier strategy (monotone), for comparison."""
    r = ManeuverNLP(ipopt_options={'mu_strategy': 'monotone'}).solve(p, x0)
    print(
        f"   IPOPT with a monotone barrier (FATROP's only strategy), cold: {r.status}, "
        f'{r.iterations} iterations, {r.solve_time:.2f} s; T = {r.time:.6f} s '
        f'({r.time / cold.time - 1:+.1e})'
    )


def main():
    design = make_design({})
    nlp, p, x0, cold = iteration_floor(design)
    conditioning(nlp, cold)
    p_new = p.copy()
    p_new[PARAMETER_NAMES.index('speed')] *= 1.01
    newton_resolve(nlp, cold, p, 'same design, from the solution', cold.vector)
    newton_resolve(
        nlp, cold, p_new, "V + 1 %, from the package's predictor", nlp.predict(cold, p_new)
    )
    fatrop(nlp, p, x0, cold)
    monotone_ipopt(p, x0, cold)


if __name__ == '__main__':
    main()
