"""
A study's result depends on its input alone: not on the BLAS thread count of the machine.

C-active from the A2 optimum parted at the fourth SLSQP iteration under 1 and 2 OpenBLAS
threads and ended at two local optima (1578.5 m and 1570.1 m) before scmdao.core.threads set
every BLAS to one thread. Each run here is a process of its own, so that the environment's
thread count is the one its libraries start with.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from threadpoolctl import threadpool_info

ROOT = Path(__file__).resolve().parents[1]
RUN = """
import json, sys
from pathlib import Path
from tests.problem.test_reference_strategy import A2_OPTIMUM, _c_active
from threadpoolctl import threadpool_info
s = _c_active(Path(sys.argv[1]), 'c_active', A2_OPTIMUM)
s['threads'] = sorted({i['num_threads'] for i in threadpool_info()})
print(json.dumps(s))
"""


def _study(tmp_path, threads):
    env = dict(os.environ, OPENMDAO_REPORTS='0', OPENBLAS_NUM_THREADS=str(threads))
    env['OMP_NUM_THREADS'] = str(threads)
    out = tmp_path / f'threads_{threads}'
    p = subprocess.run(
        [sys.executable, '-c', RUN, str(out)],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_importing_scmdao_sets_every_blas_to_one_thread():
    import scmdao  # noqa: F401

    info = threadpool_info()
    assert info, 'threadpoolctl found no BLAS'
    assert {i['num_threads'] for i in info} == {1}


@pytest.mark.integration
def test_c_active_from_a2_is_the_same_under_one_and_two_blas_threads(tmp_path):
    one, two = _study(tmp_path, 1), _study(tmp_path, 2)
    assert one['threads'] == two['threads'] == [1]
    assert one['success'] and two['success']
    assert one['performance']['range_m'] == two['performance']['range_m']
    assert one['design'] == two['design']
    assert one['performance']['maneuver_time_s'] == two['performance']['maneuver_time_s']
    assert one['n_model_evals'] == two['n_model_evals']
