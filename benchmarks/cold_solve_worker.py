"""
Worker of bench_cold_solves.py: cold level trims and maneuvers of a list of designs.

It uses only ``scmdao.api.trim`` and ``scmdao.api.maneuver``, so that the same file runs on the
tree under test and on an earlier revision (the benchmark puts that revision first on
PYTHONPATH). Prints one JSON line per design.

Run:  python benchmarks/cold_solve_worker.py DESIGNS.json
"""

import json
import os
import sys
import time

os.environ.setdefault('OPENMDAO_REPORTS', '0')


def main():
    """Solve every design of the file and print its line."""
    import scmdao.api as sc

    designs = json.load(open(sys.argv[1]))['designs']
    for k, d in enumerate(designs):
        row = {'index': k, 'trim': False, 'maneuver': False}
        t0 = time.perf_counter()
        try:
            sc.trim(d)
            row['trim'] = True
        except Exception as err:
            row['error'] = f'trim: {str(err).splitlines()[0][:120]}'
        if row['trim']:
            try:
                r = sc.maneuver(d)
                row.update(
                    maneuver=bool(r.success),
                    time_s=float(r.time),
                    iterations=int(getattr(r, 'iterations_total', 0) or r.iterations),
                )
            except Exception as err:
                row['error'] = f'maneuver: {str(err).splitlines()[0][:120]}'
        row['wall_s'] = time.perf_counter() - t0
        print(json.dumps(row), flush=True)


if __name__ == '__main__':
    main()
