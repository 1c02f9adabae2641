"""
Benchmark: a design-space map evaluated serially and on K MPI ranks, side by side in one run.

Both runs are the same command, ``scmdao map CASE --grid NxM``, once as a plain process and
once under ``mpiexec -n K``, each alone on the machine, one after the other. Prints both wall
times (of the whole command: start-up, evaluation, reading back and plotting), the speed-up,
and the largest difference between the two maps at any grid point (they must agree to the
solvers' tolerance).

Run:  .venv/bin/python benchmarks/bench_map_mpi.py [--case cases/b_active.toml] [--grid 21x21]
      [--ranks 2] [--tmax 6,5.5,5,4.5] [--out out/bench_map]

Needs the MPI extra (scripts/install_mpi.sh).
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from scmdao.maps.reader import COMPARED_FIELDS, read_map

FIELDS = COMPARED_FIELDS


def run(cmd, env):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f'{" ".join(cmd)} failed:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}')
    return wall, p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--case', default='cases/b_active.toml')
    ap.add_argument('--grid', default='21x21')
    ap.add_argument('--ranks', type=int, default=2)
    ap.add_argument('--tmax', default='6,5.5,5,4.5')
    ap.add_argument('--out', default='out/bench_map')
    args = ap.parse_args()
    bindir = Path(sys.executable).parent
    mpiexec = bindir / 'mpiexec'
    if not mpiexec.exists():
        sys.exit('mpiexec not found beside the interpreter: install the MPI extra first')
    env = dict(os.environ, OPENMDAO_REPORTS='0', OPENBLAS_NUM_THREADS='1')
    base = [
        sys.executable,
        '-m',
        'scmdao.cli',
        'map',
        args.case,
        '--grid',
        args.grid,
        '--tmax',
        args.tmax,
        '--quiet',
    ]
    out = Path(args.out)
    t_serial, _ = run([*base, '--out', str(out / 'serial')], env)
    t_mpi, _ = run([str(mpiexec), '-n', str(args.ranks), *base, '--out', str(out / 'mpi')], env)
    a, b = read_map(out / 'serial' / 'cases.sql'), read_map(out / 'mpi' / 'cases.sql')
    worst = 0.0
    for k in FIELDS:
        both = np.isfinite(a[k]) & np.isfinite(b[k])
        if not np.array_equal(np.isfinite(a[k]), np.isfinite(b[k])):
            worst = np.inf
        if both.any():
            rel = np.abs(a[k][both] - b[k][both]) / np.maximum(1e-12, np.abs(a[k][both]))
            worst = max(worst, float(rel.max()))
    same_fail = np.array_equal(a['failed'], b['failed'])
    n = a['x'].size * a['y'].size
    print(
        f'map {args.case} {args.grid} ({n} points, {len(a["failures"])} failed), '
        f'{os.cpu_count()} cores'
    )
    print('| run | wall (s) | s / point | speed-up |')
    print('|---|---|---|---|')
    print(f'| serial | {t_serial:.1f} | {t_serial / n:.3f} | 1.00 |')
    print(f'| mpiexec -n {args.ranks} | {t_mpi:.1f} | {t_mpi / n:.3f} | {t_serial / t_mpi:.2f} |')
    print(
        f'largest relative difference at any grid point: {worst:.2e}; '
        f'same failed points: {same_fail}; recorder files: {b["files"]}'
    )


if __name__ == '__main__':
    main()
