"""
Benchmark of the maneuver optimal control problem, printed side by side from one run.

For the nominal design and two others: a cold solve (one start, from the turn-trim guess), a
warm re-solve after a 1 % change of the speed, the cost of the post-optimal derivative (the
gradient of the Lagrangian in p at the solution, which is what -lam_p costs), and the cost of a
central finite-difference gradient over the 8 design variables (16 warm solves). Also the grid
check: T at N and 2N intervals.

Run:  .venv/bin/python benchmarks/bench_maneuver.py [--intervals 40] [--no-grid]
"""

import argparse
import time

import numpy as np

from scmdao.geometry.design import DESIGN_VARIABLES, make_design
from scmdao.maneuver.solve import maneuver, maneuver_nlp
from scmdao.trim.solve import trim

DESIGNS = {
    'nominal': {},
    'dc70_V85': {'cavitator_diameter': 0.07, 'speed': 85.0},
    'fins22_x380': {'fin_span': 0.22, 'fin_root_x': 3.8},
}


def lagrangian_gradient_cost(nlp, result, p, repeats=20):
    """Time of evaluating grad_p (f + lam_g^T g) at the solution: the envelope derivative."""
    f = nlp._grad_p_lagrangian
    lam_g = result.multipliers[1]
    t0 = time.perf_counter()
    for _ in range(repeats):
        g = f(result.vector, p, lam_g)
    return (time.perf_counter() - t0) / repeats, np.asarray(g).ravel()


def main():
    """Run the benchmark and print the table."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--intervals', type=int, default=40)
    ap.add_argument('--no-grid', action='store_true')
    args = ap.parse_args()
    n = args.intervals
    nlp = maneuver_nlp(n)
    print(
        f'maneuver NLP, N = {n}: {nlp.n_variables} variables, {nlp.n_constraints} '
        f'constraints, built in {nlp.build_time:.2f} s\n'
    )
    rows = []
    for name, values in DESIGNS.items():
        d = make_design(values)
        chi = np.deg2rad(40.0)
        p = nlp.parameters(d.as_dict(), chi)
        level = trim(d, limits=nlp.limits.controls).vector
        turn = trim(d, load_factor=1.5, limits=nlp.limits.controls).vector
        cold = nlp.solve(p, nlp.initial_guess(level, turn, d.speed, chi))
        best = maneuver(d, intervals=n)
        d2 = make_design(d.as_dict(), speed=d.speed * 1.01)
        warm = maneuver(d2, intervals=n, warm_start=best)
        t_grad, _ = lagrangian_gradient_cost(nlp, best, p)
        t0 = time.perf_counter()
        fd = {}
        for k in DESIGN_VARIABLES:
            h = 1e-4 * d.as_dict()[k]
            tp = maneuver(
                make_design(d.as_dict(), **{k: d.as_dict()[k] + h}), intervals=n, warm_start=best
            ).objective
            tm = maneuver(
                make_design(d.as_dict(), **{k: d.as_dict()[k] - h}), intervals=n, warm_start=best
            ).objective
            fd[k] = (tp - tm) / (2 * h)
        t_fd = time.perf_counter() - t0
        rel = max(
            abs(fd[k] - best.sensitivity[k]) / max(abs(fd[k]), 1e-3) for k in DESIGN_VARIABLES
        )
        rows.append((name, cold, best, warm, t_grad, t_fd, rel))

    hdr = (
        f'{"design":10s} {"T* (s)":>8s} {"cold it":>7s} {"cold s":>7s} {"warm it":>7s} '
        f'{"warm s":>7s} {"warm/cold":>9s} {"dT/dp s":>8s} {"deriv/solve":>11s} '
        f'{"FD grad s":>9s} {"FD/deriv":>9s} {"|env-FD|":>8s}'
    )
    print(hdr)
    print('-' * len(hdr))
    for name, cold, best, warm, t_grad, t_fd, rel in rows:
        ratio = warm.solve_time / cold.solve_time
        print(
            f'{name:10s} {best.time:8.4f} {cold.iterations:7d} {cold.solve_time:7.2f} '
            f'{warm.iterations:7d} {warm.solve_time:7.2f} {ratio:9.3f} '
            f'{t_grad:8.5f} {t_grad / cold.solve_time:11.2e} {t_fd:9.2f} '
            f'{t_fd / max(t_grad, 1e-12):9.0f} {rel:8.1e}'
        )
    print(
        '\ncold: one solve from the turn-trim guess; warm: primal-dual warm start after V +1 %; '
        'deriv: grad_p of the Lagrangian at the solution (= -lam_p, what the component '
        'returns); FD: central differences over the 8 design variables, 16 warm solves; '
        '|env-FD|: worst relative difference between the two gradients.'
    )
    if not args.no_grid:
        t1 = maneuver(intervals=n).time
        t2 = maneuver(intervals=2 * n).time
        print(
            f'\ngrid: T(N={n}) = {t1:.5f} s, T(N={2 * n}) = {t2:.5f} s, change '
            f'{100 * (t2 - t1) / t1:+.3f} %'
        )


if __name__ == '__main__':
    main()
