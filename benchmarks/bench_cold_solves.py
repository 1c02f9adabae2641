"""
Robustness of cold solves on 40 seeded random designs of the A2 box, before and after a change.

The designs are fixed in ``benchmarks/data/a2_random_designs.json`` (how they were drawn is in
the file). For each design the worker solves the lowest-thrust level trim and, where it exists,
the 40 deg minimum-time maneuver from a cold start (`scmdao.api.maneuver` with its default
starts). The same worker runs on this tree and on an earlier revision (checked out in a
temporary git worktree), the two side by side, one process each, and the table compares level-trim
successes, maneuver successes, IPOPT iterations and wall time (median, max).

Run:  .venv/bin/python benchmarks/bench_cold_solves.py [--before REV] [--out DIR]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / 'benchmarks' / 'data' / 'a2_random_designs.json'
WORKER = ROOT / 'benchmarks' / 'cold_solve_worker.py'


def _start(tree):
    env = dict(os.environ, PYTHONPATH=str(tree), OPENMDAO_REPORTS='0')
    return subprocess.Popen(
        [sys.executable, str(WORKER), str(DESIGNS)],
        cwd=tree,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )


def _stats(rows):
    trims = sum(r['trim'] for r in rows)
    ok = [r for r in rows if r['maneuver']]
    its = [r['iterations'] for r in ok]
    wall = [r['wall_s'] for r in rows if r['trim']]
    return {
        'designs': len(rows),
        'level trim found': trims,
        'maneuver solved': len(ok),
        'maneuver failed (trim found)': trims - len(ok),
        'IPOPT iterations, median': float(np.median(its)) if its else None,
        'IPOPT iterations, max': max(its) if its else None,
        'wall per design with a trim, median (s)': float(np.median(wall)) if wall else None,
        'wall per design with a trim, max (s)': max(wall) if wall else None,
    }


def main():
    """Run both trees and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--before', default='63c0e68', help='revision to compare (default 63c0e68)')
    ap.add_argument('--out', default='out/bench_cold_solves', help='directory for the JSON')
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / 'before'
        subprocess.run(
            ['git', 'worktree', 'add', '--detach', str(old), args.before],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            procs = {'before': _start(old), 'after': _start(ROOT)}
            rows = {k: [json.loads(line) for line in p.stdout] for k, p in procs.items()}
            for p in procs.values():
                p.wait()
        finally:
            subprocess.run(['git', 'worktree', 'remove', '--force', str(old)], cwd=ROOT)
    stats = {k: _stats(v) for k, v in rows.items()}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'cold_solves.json').write_text(json.dumps({'rows': rows, 'stats': stats}, indent=1))
    print(f'| {len(rows["after"])} designs of the A2 box | before ({args.before}) | after |')
    print('|---|---:|---:|')
    for key in stats['after']:
        b, a = stats['before'][key], stats['after'][key]
        fb = f'{b:.1f}' if isinstance(b, float) else b
        fa = f'{a:.1f}' if isinstance(a, float) else a
        print(f'| {key} | {fb} | {fa} |')
    fails = {
        k: sorted({r['error'].split(':')[0] for r in v if 'error' in r}) for k, v in rows.items()
    }
    print(f'\nfailure kinds: {fails}')


if __name__ == '__main__':
    main()
