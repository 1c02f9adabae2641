"""
Benchmark of the maneuver optimal control problem, printed side by side from one run.

Two ways of evaluating IPOPT's derivatives (`ManeuverNLP`'s ``derivatives``): ``expanded``, one
SX graph of the whole NLP differentiated as a whole and run on CasADi's virtual machine (as
before the block derivatives), and ``compiled``, the derivatives of the small functions of
`scmdao.maneuver.blocks`, compiled to C and assembled (`scmdao.core.block_nlp`). For each:

- build time of the NLP (for ``compiled`` with an empty cache, which compiles, and with a warm
  cache, which loads the library);
- on the nominal design and two others: a cold solve (one start, from the n = 1.5 turn-trim
  guess), a warm re-solve after a 1 % change of the speed, and the cost of one IPOPT iteration
  split from the solver's statistics into function evaluations (f, g, grad f), constraint
  Jacobian, Lagrangian Hessian and the rest (IPOPT's linear algebra and bookkeeping);
- the relative difference of T* and of dT*/dp between the two.

With ``--study`` it also runs the C-active study once per mode in a subprocess and prints its
maneuver solves and wall time.

Run:  .venv/bin/python benchmarks/bench_maneuver.py [--intervals 40] [--study]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from scmdao.geometry.design import make_design
from scmdao.maneuver.transcription import PARAMETER_NAMES, ManeuverNLP
from scmdao.trim.solve import trim

DESIGNS = {
    'nominal': {},
    'dc70_V85': {'cavitator_diameter': 0.07, 'speed': 85.0},
    'fins22_x380': {'fin_span': 0.22, 'fin_root_x': 3.8},
}
MODES = ('expanded', 'compiled')
ROOT = Path(__file__).resolve().parents[1]


def split(stats, wall):
    """Per-iteration cost (ms): functions, Jacobian, Hessian, the rest."""
    it = max(stats['iter_count'], 1)
    fun = sum(stats.get(f't_wall_nlp_{k}', 0.0) for k in ('f', 'g', 'grad_f'))
    jac, hess = stats.get('t_wall_nlp_jac_g', 0.0), stats.get('t_wall_nlp_hess_l', 0.0)
    return [1e3 * v / it for v in (wall, fun, jac, hess, wall - fun - jac - hess)]


def solve_designs(nlp):
    """Cold solve, warm re-solve after V +1 %, and the split, for each design."""
    out = {}
    chi = np.deg2rad(40.0)
    for name, values in DESIGNS.items():
        d = make_design(values)
        p = nlp.parameters(d.as_dict(), chi)
        level = trim(d, limits=nlp.limits.controls).vector
        turn = trim(d, load_factor=1.5, limits=nlp.limits.controls).vector
        cold = nlp.solve(p, nlp.initial_guess(level, turn, d.speed, chi))
        cold_split = split(nlp._cold.stats(), cold.solve_time)
        d2 = make_design(d.as_dict(), speed=d.speed * 1.01)
        p2 = nlp.parameters(d2.as_dict(), chi)
        warm = nlp.solve(p2, nlp.predict(cold, p2), warm=cold.multipliers)
        out[name] = (cold, warm, cold_split)
    return out


def build(mode, n, cache):
    """An NLP built with the compile cache in ``cache``; and the build time."""
    os.environ['SCMDAO_CACHE_DIR'] = str(cache)
    t0 = time.perf_counter()
    nlp = ManeuverNLP(n, derivatives=mode)
    return nlp, time.perf_counter() - t0


def study(mode):
    """C-active in a subprocess with this mode: maneuver solves, wall time, range, T."""
    with tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, SCMDAO_MANEUVER_DERIVATIVES=mode, OPENMDAO_REPORTS='0')
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                '-m',
                'scmdao.cli',
                'run',
                str(ROOT / 'cases/c_active.toml'),
                '--out',
                out,
            ],
            env=env,
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
        s = json.loads((Path(out) / 'summary.json').read_text())
    perf = s['performance']
    return s['n_maneuver_solves'], wall, perf['range_m'], perf['maneuver_time_s']


def main():
    """Run the benchmark and print the tables."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--intervals', type=int, default=40)
    ap.add_argument('--study', action='store_true', help='also run C-active once per mode')
    args = ap.parse_args()
    n = args.intervals
    res, builds = {}, {}
    with tempfile.TemporaryDirectory() as cache:
        for mode in MODES:
            nlp, t_build = build(mode, n, cache)
            warm_build = build(mode, n, cache)[1] if mode == 'compiled' else None
            builds[mode] = (t_build, warm_build, nlp.derivatives)
            res[mode] = solve_designs(nlp)
    print(f'maneuver NLP, N = {n}: {nlp.n_variables} variables, {nlp.n_constraints} constraints\n')
    print(f'{"derivatives":12s} {"build, empty cache (s)":>23s} {"build, warm cache (s)":>22s}')
    for mode, (t, w, used) in builds.items():
        print(f'{used:12s} {t:23.2f} {"-" if w is None else f"{w:.2f}":>22s}')
    hdr = (
        f'\n{"design":12s} {"derivatives":11s} {"T* (s)":>10s} {"cold it":>7s} {"cold s":>7s} '
        f'{"warm it":>7s} {"warm s":>7s} {"warm/cold":>9s} {"ms/it":>6s} {"fun":>5s} '
        f'{"jac":>5s} {"hess":>5s} {"rest":>5s}'
    )
    print(hdr)
    print('-' * len(hdr))
    for name in DESIGNS:
        for mode in MODES:
            cold, warm, (tot, fun, jac, hess, rest) = res[mode][name]
            print(
                f'{name:12s} {mode:11s} {cold.time:10.6f} {cold.iterations:7d} '
                f'{cold.solve_time:7.3f} {warm.iterations:7d} {warm.solve_time:7.3f} '
                f'{warm.solve_time / cold.solve_time:9.3f} {tot:6.2f} {fun:5.2f} {jac:5.2f} '
                f'{hess:5.2f} {rest:5.2f}'
            )
    print('\nsame answer, compiled against expanded (relative differences):')
    for name in DESIGNS:
        a, b = res['expanded'][name][0], res['compiled'][name][0]
        big = max(abs(v) for v in a.sensitivity.values())
        ds = max(abs(b.sensitivity[k] - a.sensitivity[k]) for k in PARAMETER_NAMES) / big
        print(f'  {name:12s} T* {abs(b.time - a.time) / a.time:.1e}   dT*/dp {ds:.1e}')
    print(
        '\ncold: one solve from the n = 1.5 turn-trim guess; warm: primal-dual warm start after '
        'V +1 %; ms/it: wall per IPOPT iteration of the cold solve, split into function '
        'evaluations (f, g, grad f), constraint Jacobian, Lagrangian Hessian and the rest '
        "(IPOPT's linear algebra, MUMPS, and bookkeeping); dT*/dp: worst difference over the "
        'parameters, relative to the largest.'
    )
    if args.study:
        print(
            f'\n{"C-active":12s} {"maneuver solves":>15s} {"wall (s)":>9s} {"D (m)":>8s} '
            f'{"T (s)":>7s}'
        )
        for mode in MODES:
            solves, wall, rng, t = study(mode)
            print(f'{mode:12s} {solves:15d} {wall:9.1f} {rng:8.1f} {t:7.3f}')


if __name__ == '__main__':
    main()
