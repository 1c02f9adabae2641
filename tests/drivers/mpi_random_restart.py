"""
Test helper, run by tests/test_mpi.py as
``mpiexec -n K python -m tests.drivers.mpi_random_restart OUT B``.

Runs the islands problem of tests/drivers/test_random_restart.py with the RandomRestart driver,
search batches of B samples spread over the ranks, recording to OUT (per-rank files under MPI), and
prints the final design and the stage table as JSON on rank 0.
"""

import json
import sys

from openmdao.utils.mpi import MPI

from tests.drivers.test_random_restart import build, rr


def main(out, batch):
    d = rr(radius=0.1, seed=0, max_samples=200, search_batch=batch, run_parallel=True)
    p = build(d, out)
    p.run_driver()
    p.cleanup()
    if MPI is None or MPI.COMM_WORLD.rank == 0:
        x, y = float(p.get_val('x')[0]), float(p.get_val('y')[0])
        print(json.dumps({'x': x, 'y': y, 'copies': d.model_copies, 'stages': d.stage_summary}))


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]))
