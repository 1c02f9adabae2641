"""
Design drivers side by side: plain SLSQP, the reference's strategy and GlobalSearch.

For each study (B-active, C-active, and the C-sweep's T_max points, each run on its own from the
nominal start) and each method, the study's case file is run with its ``[driver]`` table
replaced:

- ``SLSQP``: `om.ScipyOptimizeDriver` from the nominal start (deterministic: one run);
- ``RandomRestart``: the reference's strategy (SPEC section 9), one run per seed;
- ``GlobalSearch``: the global driver, one run per seed (its defaults otherwise).

Each run is one process (``scmdao run``'s Python entry, `scmdao.api.run_study`, quiet, no N2),
``--jobs`` at a time. The table gives, per study and method: the best feasible range over the
seeds, how many seeds reached the best design known for the study (within ``--match``, relative,
of the best feasible range over every method of this run and the figures of
``benchmarks/data/best_known.json``: maps, sweeps, fronts), the median maneuver solves, model
evaluations and driver wall time per run. Every run's folder stays under ``--out`` (its
``summary.json``, ``report.md`` and ``cases.sql``), and ``results.json`` holds every row.

Run:  .venv/bin/python benchmarks/bench_global.py [--seeds 5] [--jobs 2] [--studies ...]
      [--methods ...] [--out DIR]
"""

import argparse
import copy
import json
import os
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KNOWN = ROOT / 'benchmarks' / 'data' / 'best_known.json'
SWEEP_TMAX = (6.0, 5.5, 5.0, 4.5, 4.25, 4.0)
METHODS = ('SLSQP', 'RandomRestart', 'GlobalSearch')
#: RandomRestart's settings where the study's case file has none (C-active's).
RR_DEFAULTS = {'radius': 0.1, 'max_samples': 30}


def studies():
    """Study name -> the case-file dictionary it runs."""
    out = {}
    for name in ('b_active', 'c_active'):
        with open(ROOT / 'cases' / f'{name}.toml', 'rb') as f:
            out[name] = tomllib.load(f)
    with open(ROOT / 'cases' / 'c_sweep.toml', 'rb') as f:
        sweep = tomllib.load(f)
    for t in SWEEP_TMAX:
        d = copy.deepcopy(sweep)
        d.pop('sweep', None)
        d['constraints']['maneuver']['max_time'] = t
        d['name'] = f'c_sweep_{t:g}'
        d['description'] = f'C-sweep point T_max = {t:g} s, from the nominal start'
        out[d['name']] = d
    return out


def run_spec(study, data, method, seed):
    """The case dictionary of one run: the study's, its driver table replaced."""
    d = copy.deepcopy(data)
    base = dict(d.get('driver', {}))
    drv = {k: base[k] for k in ('maxiter', 'tol', 'objective_ref') if k in base}
    drv['name'] = method
    if method == 'RandomRestart':
        drv.update({k: base.get(k, v) for k, v in RR_DEFAULTS.items()})
        drv['seed'] = seed
    elif method == 'GlobalSearch':
        drv['seed'] = seed
    d['driver'] = drv
    d['name'] = f'{study}_{method}' + ('' if method == 'SLSQP' else f'_s{seed}')
    return d


def worker(spec_path, out_dir):
    """Run one case dictionary (a JSON file) into out_dir; in its own process."""
    os.environ.setdefault('OPENMDAO_REPORTS', '0')
    from scmdao.api import case_from_dict, run_study

    with open(spec_path) as f:
        data = json.load(f)
    case = case_from_dict(data, name=data['name'])
    run_study(case, out_dir, quiet=True, n2_dir=None)


def _one(spec, out, method, study, seed):
    run_dir = out / spec['name']
    run_dir.mkdir(parents=True, exist_ok=True)
    spec_path = run_dir / 'case.json'
    spec_path.write_text(json.dumps(spec, indent=1))
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, __file__, '--worker', str(spec_path), str(run_dir)],
        env=dict(os.environ, OPENMDAO_REPORTS='0', PYTHONPATH=str(ROOT)),
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    row = {'study': study, 'method': method, 'seed': seed, 'process_s': wall}
    summary = run_dir / 'summary.json'
    if proc.returncode != 0 or not summary.exists():
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ['']
        row.update({'status': 'error', 'error': tail[0]})
        return row
    s = json.loads(summary.read_text())
    perf = s.get('performance') or {}
    row.update(
        {
            'status': s.get('status'),
            'feasible': bool(s.get('feasible')),
            'range_m': perf.get('range_m'),
            'maneuver_time_s': perf.get('maneuver_time_s'),
            'maneuver_solves': s.get('n_maneuver_solves'),
            'model_evals': s.get('n_model_evals'),
            'wall_s': s.get('wall_s'),
            'design': s.get('design'),
        }
    )
    return row


def _write_atomic(path, text):
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_text(text)
    os.replace(tmp, path)


def best_known(rows):
    """Study -> (best feasible range, where it comes from)."""
    known = json.loads(KNOWN.read_text()) if KNOWN.exists() else {}
    out = {}
    for study in {r['study'] for r in rows}:
        cands = [
            (r['range_m'], f'{r["method"]} seed {r["seed"]}')
            for r in rows
            if r['study'] == study and r.get('feasible') and r.get('range_m') is not None
        ]
        for k in known.get(study, []):
            cands.append((k['range_m'], k['source']))
        out[study] = max(cands) if cands else (None, 'no feasible design')
    return out


def table(rows, match):
    """The markdown table of the runs."""
    best = best_known(rows)
    lines = [
        '| study | best known (m) | method | runs | best feasible (m) | reached best known | '
        'maneuver solves | model evaluations | driver wall (s) |',
        '|---|---:|---|---:|---:|:---:|---:|---:|---:|',
    ]
    order = list(studies())
    for study in sorted(
        {r['study'] for r in rows},
        key=lambda s: (s not in order, order.index(s) if s in order else s),
    ):
        ref = best[study][0]
        for method in METHODS:
            rs = [r for r in rows if r['study'] == study and r['method'] == method]
            if not rs:
                continue
            feas = [r['range_m'] for r in rs if r.get('feasible') and r.get('range_m')]
            reached = sum(1 for v in feas if ref is not None and abs(v - ref) <= match * abs(ref))

            def med(key, rs=rs):
                v = [r[key] for r in rs if r.get(key) is not None]
                return f'{np.median(v):.0f}' if v else 'n/a'

            lines.append(
                f'| {study} | {"n/a" if ref is None else f"{ref:.2f}"} | {method} | {len(rs)} | '
                f'{f"{max(feas):.2f}" if feas else "none"} | {reached}/{len(rs)} | '
                f'{med("maneuver_solves")} | {med("model_evals")} | {med("wall_s")} |'
            )
    lines.append('')
    lines.append('Best known per study: ' + '; '.join(f'{s}: {b[1]}' for s, b in best.items()))
    return '\n'.join(lines)


def main():
    """Run the methods on the studies and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--seeds', type=int, default=5, help='seeds of the seeded methods')
    ap.add_argument('--jobs', type=int, default=2, help='runs at a time (processes)')
    ap.add_argument('--studies', default='all', help='comma-separated study names, or all')
    ap.add_argument('--methods', default=','.join(METHODS), help='comma-separated methods')
    ap.add_argument('--match', type=float, default=1e-4, help='relative tolerance of "reached"')
    ap.add_argument('--out', default='out/bench_global', help='folder of the runs')
    ap.add_argument('--table-only', action='store_true', help='re-make the table from --out')
    ap.add_argument('--worker', nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(*args.worker)
        return 0
    all_studies = studies()
    names = list(all_studies) if args.studies == 'all' else args.studies.split(',')
    methods = args.methods.split(',')
    bad = [n for n in names if n not in all_studies] + [m for m in methods if m not in METHODS]
    if bad or args.seeds < 1 or args.jobs < 1:
        print(
            f'bench_global: bad value {bad or [args.seeds, args.jobs]}; studies: '
            f'{list(all_studies)}, methods: {list(METHODS)}, --seeds and --jobs >= 1',
            file=sys.stderr,
        )
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = out / 'results.json'
    rows = json.loads(results.read_text()) if results.exists() else []
    if not args.table_only:
        done = {
            (r['study'], r['method'], r['seed'])
            for r in rows
            if r['status'] not in ('error', 'interrupted')
        }
        todo = []
        for study in names:
            for method in methods:
                for seed in [0] if method == 'SLSQP' else range(args.seeds):
                    if (study, method, seed) not in done:
                        spec = run_spec(study, all_studies[study], method, seed)
                        todo.append((spec, out, method, study, seed))
        rows = [r for r in rows if (r['study'], r['method'], r['seed']) in done]
        print(f'bench_global: {len(todo)} runs, {args.jobs} at a time, into {out}', flush=True)
        t0 = time.perf_counter()
        pool = ThreadPoolExecutor(args.jobs)
        futures = [pool.submit(_one, *a) for a in todo]
        try:
            for i, future in enumerate(as_completed(futures)):
                row = future.result()
                rows.append(row)
                _write_atomic(results, json.dumps(rows, indent=1))
                r = row
                print(
                    f'[{i + 1}/{len(todo)}] {r["study"]} {r["method"]} seed {r["seed"]}: '
                    f'{r.get("status")} feasible={r.get("feasible")} '
                    f'range={r.get("range_m")} solves={r.get("maneuver_solves")} '
                    f'wall={r.get("wall_s")}  ({time.perf_counter() - t0:.0f} s)',
                    flush=True,
                )
        finally:
            # on an interrupt: the runs not started are dropped (a run again does them)
            pool.shutdown(wait=True, cancel_futures=True)
    print(table(rows, args.match))
    return 0


if __name__ == '__main__':
    sys.exit(main())
