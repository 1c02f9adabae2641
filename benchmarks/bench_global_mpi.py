"""
Benchmark: GlobalSearch's sample and screen stages serially and on K MPI ranks, in one run.

The case is C-active's design problem (``--case``, default cases/c_active.toml) with
``[driver] name = "GlobalSearch"`` and its defaults for the stages spread over the model copies
(``n_samples``, ``n_screen``, ``seed``), and a short local stage (one start from the best
candidate, no run from the case's start, no polish), so that the benchmark times what is spread
and still checks that both runs end at the same design. Both runs are the same command,
``scmdao run``, once as a plain process and once under ``mpiexec -n K``, one after the other.
Prints the wall time of each spread stage (``stages.<stage>.wall_s`` of ``summary.json``, rank
0), the speed-up, whether the recorded cases (names, successes, designs) are the same, and the
difference of the final designs.

Run:  .venv/bin/python benchmarks/bench_global_mpi.py [--case cases/c_active.toml] [--ranks 2]
      [--out out/bench_global_mpi]

Needs the MPI extra (scripts/install_mpi.sh).
"""

import argparse
import json
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
from bench_map_mpi import run  # the same timed command, checked

from scmdao.core.recording import driver_cases

SHORT_LOCAL = {'n_starts': 1, 'include_initial': False, 'polish': False}


def _toml(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return '{ ' + ', '.join(f'{k} = {_toml(v)}' for k, v in value.items()) + ' }'
    if isinstance(value, list):
        return '[' + ', '.join(_toml(v) for v in value) + ']'
    return repr(value)


def write_case(src, path):
    """The GlobalSearch version of a case file (TOML: scalars, tables, inline tables)."""
    with open(src, 'rb') as f:
        data = tomllib.load(f)
    base = data.get('driver', {})
    data['driver'] = {
        'name': 'GlobalSearch',
        **{k: base[k] for k in ('maxiter', 'tol', 'objective_ref') if k in base},
        **SHORT_LOCAL,
    }
    data['name'] = f'{data["name"]}_gs_mpi'
    data.pop('sweep', None)
    lines = [f'{k} = {_toml(v)}' for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if not isinstance(v, dict):
            continue
        if v and all(isinstance(t, dict) for t in v.values()):  # [design_variables.speed]
            for kk, t in v.items():
                lines += [f'\n[{k}.{kk}]', *(f'{a} = {_toml(b)}' for a, b in t.items())]
        else:  # a table of values, inline tables among them (constraints.turn)
            lines += [f'\n[{k}]', *(f'{a} = {_toml(b)}' for a, b in v.items())]
    Path(path).write_text('\n'.join(lines) + '\n')


def recorded(folder):
    """(name, success, design) of every driver case of a run folder, in the run's order."""
    _, cases = driver_cases(folder / 'cases.sql')
    out = []
    for c in cases:
        x = np.concatenate([np.ravel(v) for v in c.get_design_vars(scaled=False).values()])
        out.append((c.name.split(':')[0].split('_rank')[0], int(c.success), x))
    return out


def main():
    """Run the case serially and on K ranks; print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--case', default='cases/c_active.toml')
    ap.add_argument('--ranks', type=int, default=2)
    ap.add_argument('--out', default='out/bench_global_mpi')
    args = ap.parse_args()
    mpiexec = Path(sys.executable).parent / 'mpiexec'
    if not mpiexec.exists():
        sys.exit('mpiexec not found beside the interpreter: install the MPI extra first')
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    case = out / 'case.toml'
    write_case(args.case, case)
    env = dict(os.environ, OPENMDAO_REPORTS='0', OPENBLAS_NUM_THREADS='1')
    base = [sys.executable, '-m', 'scmdao.cli', 'run', str(case), '--quiet', '--n2-dir', str(out)]
    walls = {
        'serial': run([*base, '--out', str(out / 'serial')], env)[0],
        'mpi': run([str(mpiexec), '-n', str(args.ranks), *base, '--out', str(out / 'mpi')], env)[0],
    }
    s = {k: json.loads((out / k / 'summary.json').read_text()) for k in walls}
    print(
        f'GlobalSearch on {args.case} ({os.cpu_count()} cores), serial and mpiexec -n {args.ranks}'
    )
    print('| stage | evaluations | serial (s) | MPI (s) | speed-up |')
    print('|---|---:|---:|---:|---:|')
    for stage in ('sample', 'screen'):
        a, b = s['serial']['stages'][stage], s['mpi']['stages'][stage]
        print(
            f'| {stage} | {a["evaluations"]} | {a["wall_s"]:.1f} | {b["wall_s"]:.1f} | '
            f'{a["wall_s"] / b["wall_s"]:.2f} |'
        )
    ta = sum(s['serial']['stages'][k]['wall_s'] for k in ('sample', 'screen'))
    tb = sum(s['mpi']['stages'][k]['wall_s'] for k in ('sample', 'screen'))
    print(f'| both | | {ta:.1f} | {tb:.1f} | {ta / tb:.2f} |')
    print(
        f'whole command: serial {walls["serial"]:.1f} s, MPI {walls["mpi"]:.1f} s '
        '(the local stage is not spread)'
    )
    ra, rb = recorded(out / 'serial'), recorded(out / 'mpi')
    same = len(ra) == len(rb) and all(
        x[0] == y[0] and x[1] == y[1] and np.array_equal(x[2], y[2]) for x, y in zip(ra, rb)
    )
    da = np.array([s['serial']['design'][k] for k in sorted(s['serial']['design'])])
    db = np.array([s['mpi']['design'][k] for k in sorted(s['mpi']['design'])])
    print(
        f'recorded cases: {len(ra)} serial, {len(rb)} MPI, the same names, successes and '
        f'designs: {same}; final range {s["serial"]["performance"]["range_m"]:.6f} m serial, '
        f'{s["mpi"]["performance"]["range_m"]:.6f} m MPI; largest design difference '
        f'{np.max(np.abs(da - db)):.2e}'
    )


if __name__ == '__main__':
    main()
