"""
Which cold start to try first: every start of every design solved alone, then each order scored.

For the nominal vehicle, the A1 optimum (tests/data/a1_optimum.json) and the 40 seeded designs
of ``benchmarks/data/a2_random_designs.json``, the level trim and then each cold-start guess of
`scmdao.maneuver.solve` (a steady turn trim at load factor n = 1.2, 1.5, 2, 2.5 and 3 between
level-trim ends) is solved on its own. The table then scores orders of the three default
guesses, each with the two fallback guesses after it, under the single-start rule of
`scmdao.api.maneuver` (the first start that converges is the answer): how often it gives the
fastest time of the three default starts (the multi-start answer, ``starts=3``), how far off it
is otherwise, and the IPOPT iterations it costs (median, max) against the multi-start's.

Run:  .venv/bin/python benchmarks/cold_start_order.py [--jobs 2] [--out FILE.jsonl]
"""

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

os.environ.setdefault('OPENMDAO_REPORTS', '0')

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / 'benchmarks' / 'data' / 'a2_random_designs.json'
A1 = ROOT / 'tests' / 'data' / 'a1_optimum.json'
DEFAULT = (1.2, 1.5, 2.0)
FALLBACK = (2.5, 3.0)
ORDERS = ((1.2, 1.5, 2.0), (1.5, 1.2, 2.0), (1.5, 2.0, 1.2), (2.0, 1.5, 1.2))


def _designs():
    from scmdao.geometry.design import nominal_design

    nom = nominal_design()
    out = [('nominal', nom), ('a1', {**nom, **json.loads(A1.read_text())['design']})]
    from scmdao.maneuver.reference_designs import REFERENCE_DESIGNS, reference_design

    out += [(f'reference {n}', reference_design(n)) for n in REFERENCE_DESIGNS if n != 'nominal']
    random = json.loads(DESIGNS.read_text())['designs']
    return out + [(f'random {k}', d) for k, d in enumerate(random)]


def _solve_all_starts(item):
    """Every start of one design, alone: name -> {n: {ok, T, it, s}} (None: no turn trim)."""
    from scmdao.geometry.design import make_design
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS as LIM
    from scmdao.maneuver.solve import maneuver_nlp
    from scmdao.trim.solve import TrimError, trim

    name, design = item
    d = make_design(design)
    try:
        level = trim(d, limits=LIM.controls).vector
    except TrimError:
        return {'name': name, 'trim': False}
    nlp = maneuver_nlp()
    chi = np.deg2rad(40.0)
    p = nlp.parameters(d.as_dict(), chi)
    starts = {}
    for n in (*DEFAULT, *FALLBACK):
        try:
            turn = trim(d, load_factor=n, limits=LIM.controls)
        except TrimError:
            starts[str(n)] = None
            continue
        t0 = time.perf_counter()
        r = nlp.solve(p, nlp.initial_guess(level, turn.vector, d.speed, chi))
        starts[str(n)] = {
            'ok': bool(r.success),
            'T': float(r.time),
            'it': int(r.iterations),
            's': time.perf_counter() - t0,
        }
    return {'name': name, 'trim': True, 'starts': starts}


def _walk(starts, order, keep):
    """Try the guesses in order until ``keep`` converged: (iterations spent, converged times)."""
    it, got = 0, []
    for n in order:
        v = starts.get(n)
        if v is None:
            continue
        it += v['it']
        if v['ok']:
            got.append(v['T'])
            if len(got) == keep:
                break
    return it, got


def _score(rows, order):
    """Single-start answer of an order against the multi-start answer, and iterations."""
    same = solved = fails = 0
    off, its = [], []
    for r in rows:
        st = {float(k): v for k, v in r['starts'].items()}
        multi = [v['T'] for n in DEFAULT if (v := st.get(n)) and v['ok']]
        it, times = _walk(st, (*order, *FALLBACK), 1)
        got = times[0] if times else None
        its.append(it)
        if got is None:
            fails += 1
            continue
        if not multi:
            continue
        solved += 1
        rel = (got - min(multi)) / min(multi)
        if rel < 1e-4:
            same += 1
        else:
            off.append(rel)
    return same, solved, fails, max(off, default=0.0), its


#: Rules scored against the fastest of all five guesses: (order of all five, converged starts kept).
RULES = (
    ((1.5, 2.0, 1.2, 2.5, 3.0), 1),
    ((1.5, 2.5, 2.0, 1.2, 3.0), 1),
    ((1.5, 2.0, 1.2, 2.5, 3.0), 2),
    ((1.5, 2.0, 1.2, 2.5, 3.0), 3),
)


def _score_rule(rows, order, keep):
    """A rule's answer against the fastest converged of all five guesses, and its iterations."""
    within, solved, worst, its = 0, 0, 0.0, []
    for r in rows:
        st = {float(k): v for k, v in r['starts'].items()}
        every = [v['T'] for v in st.values() if v and v['ok']]
        it, got = _walk(st, order, keep)
        its.append(it)
        if not got:
            continue
        solved += 1
        rel = (min(got) - min(every)) / min(every)
        within += rel <= 2e-3
        worst = max(worst, rel)
    return within, solved, worst, its


def _multi_iterations(rows):
    its = []
    for r in rows:
        st = {float(k): v for k, v in r['starts'].items()}
        it = sum(st[n]['it'] for n in DEFAULT if st.get(n))
        if not any(st.get(n) and st[n]['ok'] for n in DEFAULT):
            for n in FALLBACK:
                if st.get(n):
                    it += st[n]['it']
                    if st[n]['ok']:
                        break
        its.append(it)
    return its


def main():
    """Solve, then print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--jobs', type=int, default=1, help='processes (default 1)')
    ap.add_argument('--out', default=None, help='also write the per-start rows (JSON lines)')
    args = ap.parse_args()
    items = _designs()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = []
        for k, row in enumerate(pool.map(_solve_all_starts, items), 1):
            rows.append(row)
            print(f'[{k}/{len(items)}] {row["name"]}', flush=True)
    if args.out:
        Path(args.out).write_text(''.join(json.dumps(r) + '\n' for r in rows))
    rows = [r for r in rows if r['trim']]
    print(f'\n{len(rows)} of {len(items)} designs trim in level flight\n')
    print('| order | same as multi-start | worst excess of T | failed | iterations med / max |')
    print('|---|---:|---:|---:|---:|')
    for order in ORDERS:
        same, solved, fails, worst, its = _score(rows, order)
        print(
            f'| {", ".join(f"{n:g}" for n in order)} | {same} / {solved} | {100 * worst:.2f} % '
            f'| {fails} | {np.median(its):g} / {max(its)} |'
        )
    its = _multi_iterations(rows)
    print(f'| multi-start (all three) | - | - | - | {np.median(its):g} / {max(its)} |')
    print(
        '\n| rule (order, converged starts kept) | within 0.2 % of the fastest of all five | '
        'worst excess | iterations med / max |'
    )
    print('|---|---:|---:|---:|')
    for order, keep in RULES:
        within, solved, worst, its = _score_rule(rows, order, keep)
        print(
            f'| {", ".join(f"{n:g}" for n in order)}; {keep} | {within} / {solved} | '
            f'{100 * worst:.2f} % | {np.median(its):g} / {max(its)} |'
        )


if __name__ == '__main__':
    main()
