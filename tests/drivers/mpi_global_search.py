"""
Test helper, run by tests/test_mpi.py as
``mpiexec -n K python -m tests.drivers.mpi_global_search OUT``.

Runs the expensive-constraint problem of tests/drivers/test_global_search.py with the
GlobalSearch driver, its sample and screen stages spread over the ranks, recording to OUT
(per-rank files under MPI), and prints the final design and the stage table as JSON on rank 0.
"""

import json
import sys

from openmdao.utils.mpi import MPI

from tests.drivers.test_global_search import build_expensive, expensive_driver


def main(out):
    d = expensive_driver(run_parallel=True)
    p = build_expensive(d, out)
    p.run_driver()
    p.cleanup()
    if MPI is None or MPI.COMM_WORLD.rank == 0:
        x, y = float(p.get_val('x')[0]), float(p.get_val('y')[0])
        stages = {
            k: {n: v[n] for n in ('evaluations', 'failures')} for k, v in d.stage_summary.items()
        }
        print(json.dumps({'x': x, 'y': y, 'copies': d.model_copies, 'stages': stages}))


if __name__ == '__main__':
    main(sys.argv[1])
