"""
Runs on 2 MPI ranks (``mpiexec -n 2``): the same values as the serial runs.

These need the MPI extra (``scripts/install_mpi.sh``); `.ci/run` installs it, so CI runs them.
Without it they are skipped, unless ``SCMDAO_REQUIRE_MPI=1``, which makes a missing MPI a failure.
"""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest

from scmdao.cli import main
from scmdao.core.recording import case_iteration, case_stage, driver_cases
from scmdao.maps import run as map_run
from scmdao.maps.reader import COMPARED_FIELDS, read_map
from scmdao.maps.run import run_map
from scmdao.problem.case import load_case
from tests.coarse import coarse_case
from tests.drivers.test_global_search import build_expensive, expensive_driver
from tests.drivers.test_random_restart import build, rr

MPIEXEC = Path(sys.executable).with_name('mpiexec')
HAVE_MPI = MPIEXEC.exists() and importlib.util.find_spec('mpi4py') is not None
pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(
        not HAVE_MPI and os.environ.get('SCMDAO_REQUIRE_MPI') != '1',
        reason='MPI extra not installed (scripts/install_mpi.sh)',
    ),
]
FIELDS = COMPARED_FIELDS


def mpirun(args, n=2, timeout=900, module=False):
    """Run ``scmdao ARGS`` (or ``python ARGS``) on n ranks; the completed process, checked."""
    env = dict(os.environ, OPENMDAO_REPORTS='0', OPENBLAS_NUM_THREADS='1')
    prefix = [] if module else ['-m', 'scmdao.cli']
    cmd = [str(MPIEXEC), '-n', str(n), sys.executable, *prefix, *args]
    p = subprocess.run(
        cmd, env=env, capture_output=True, text=True, timeout=timeout, cwd=Path(__file__).parents[1]
    )
    assert p.returncode == 0, f'{cmd} failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}'
    return p


def test_two_rank_map_equals_serial_map(tmp_path, monkeypatch):
    # B-active's constraints with the maneuver on a coarse grid: the ranks must reproduce the
    # serial values, whatever the grid; the default one would only make every solve slower
    path = coarse_case('cases/b_active.toml', tmp_path, 'b_active_coarse')
    case = load_case(path)
    grid, xr, yr = (2, 2), (0.07, 0.08), (78.0, 84.0)
    serial = tmp_path / 'serial'
    with monkeypatch.context() as m:
        # the serial map's plots are not compared (the parallel run's are checked below)
        m.setattr(map_run, 'write_map_plots', lambda *a, **k: [])
        run_map(
            case,
            grid=grid,
            out_dir=serial,
            quiet=True,
            x_range=xr,
            y_range=yr,
            max_times=[5.5, 4.5],
        )
    par = tmp_path / 'mpi'
    p = mpirun(
        [
            'map',
            str(path),
            '--grid',
            '2x2',
            '--x-range',
            '0.07,0.08',
            '--y-range',
            '78,84',
            '--tmax',
            '5.5,4.5',
            '--out',
            str(par),
        ]
    )
    assert 'on 2 rank(s)' in p.stdout
    # one recorder file per rank, each holding its share of the points
    files = sorted(f.name for f in par.glob('cases.sql_*'))
    assert files == ['cases.sql_0', 'cases.sql_1', 'cases.sql_meta']
    for rank in (0, 1):
        cr = om.CaseReader(str(par / f'cases.sql_{rank}'))
        assert len(cr.list_cases('driver', recurse=False, out_stream=None)) == 2
    a, b = read_map(serial / 'cases.sql'), read_map(par / 'cases.sql')
    assert a['n_files'] == 1 and b['n_files'] == 2
    for key in FIELDS:
        np.testing.assert_allclose(b[key], a[key], rtol=1e-7, equal_nan=True, err_msg=key)
    assert np.isfinite(a['maneuver_time']).sum() >= 2  # the comparison covers solved maneuvers
    for key in ('failed', 'config_feasible', 'turn_feasible', 'feasible'):
        np.testing.assert_array_equal(b[key], a[key], err_msg=key)
    assert [f['reason'] for f in b['failures']] == [f['reason'] for f in a['failures']]
    sa = json.loads((serial / 'map.json').read_text())
    sb = json.loads((par / 'map.json').read_text())
    assert sb['n_ranks'] == 2 and sa['n_ranks'] == 1
    assert sb['best'] == sa['best'] and sb['grid']['failed'] == sa['grid']['failed']
    # the plots of the parallel run, and again from the per-rank files alone
    names = {'map_range.png', 'map_maneuver_time.png', 'map_feasible.png'}
    assert names <= {f.name for f in par.iterdir()}
    assert main(['plot', str(par / 'cases.sql'), '--out', str(tmp_path / 'replot')]) == 0
    assert {f.name for f in (tmp_path / 'replot').iterdir()} == names


def _recorded(path):
    _, cases = driver_cases(path)
    return [
        (case_stage(c.name), case_iteration(c.name), c.success, float(c['x'][0]), float(c['y'][0]))
        for c in cases
    ]


def test_two_rank_random_search_equals_serial_search(tmp_path):
    """The search batches spread over 2 ranks: the same samples, cases and optimum as serial."""
    serial = rr(radius=0.1, seed=0, max_samples=200, search_batch=4)
    p = build(serial, tmp_path / 'serial.sql')
    p.run_driver()
    p.cleanup()
    run = mpirun(
        ['-m', 'tests.drivers.mpi_random_restart', str(tmp_path / 'mpi.sql'), '4'], module=True
    )
    par = json.loads(run.stdout.strip().splitlines()[-1])
    assert par['copies'] == 2
    assert par['x'] == pytest.approx(p.get_val('x')[0], abs=1e-12)
    assert par['y'] == pytest.approx(p.get_val('y')[0], abs=1e-12)
    assert par['stages']['search']['evaluations'] == serial.stage_summary['search']['evaluations']
    assert par['stages']['search']['failures'] == serial.stage_summary['search']['failures']
    # the search took more than one batch, and both ranks evaluated (and recorded) samples
    assert serial.stage_summary['search']['evaluations'] > 4
    assert serial.stage_summary['search']['failures'] > 0
    for rank in (0, 1):
        names = om.CaseReader(str(tmp_path / f'mpi.sql_{rank}')).list_cases(
            'driver', recurse=False, out_stream=None
        )
        assert any(n.startswith('search') for n in names)
    # read together, the per-rank files hold exactly the serial run's cases, in its order
    assert _recorded(tmp_path / 'mpi.sql') == _recorded(tmp_path / 'serial.sql')


def test_two_rank_global_search_equals_serial_search(tmp_path):
    """GlobalSearch's sample and screen stages on 2 ranks: the serial run's cases and optimum."""
    serial = expensive_driver()
    p = build_expensive(serial, tmp_path / 'serial.sql')
    assert p.run_driver().success
    p.cleanup()
    run = mpirun(['-m', 'tests.drivers.mpi_global_search', str(tmp_path / 'mpi.sql')], module=True)
    par = json.loads(run.stdout.strip().splitlines()[-1])
    assert par['copies'] == 2
    assert par['x'] == pytest.approx(p.get_val('x')[0], abs=1e-12)
    assert par['y'] == pytest.approx(p.get_val('y')[0], abs=1e-12)
    for stage, row in serial.stage_summary.items():
        assert par['stages'][stage]['evaluations'] == row['evaluations']
        assert par['stages'][stage]['failures'] == row['failures']
    for rank in (0, 1):
        names = om.CaseReader(str(tmp_path / f'mpi.sql_{rank}')).list_cases(
            'driver', recurse=False, out_stream=None
        )
        assert any(n.startswith('sample') for n in names)
        assert any(n.startswith('screen') for n in names)
    # read together, the per-rank files hold exactly the serial run's cases, in its order
    assert _recorded(tmp_path / 'mpi.sql') == _recorded(tmp_path / 'serial.sql')


def test_two_rank_n2_of_a_model_on_both_ranks(tmp_path):
    """om.n2 gathers over the model's ranks: every rank calls it, rank 0 writes (no deadlock)."""
    p = mpirun(['n2', '--map', 'cases/b_active.toml', '--out', str(tmp_path)], timeout=300)
    assert (tmp_path / 'b_active_map.html').stat().st_size > 100_000
    assert 'wrote' in p.stdout


def test_two_rank_study_with_a_turn_writes_its_summary(tmp_path):
    """`scmdao run` of a study with a turn on 2 ranks ends: the post-optimal sensitivities (a
    sub-problem per load factor, set up on rank 0 alone) do not wait for the other rank."""
    case = tmp_path / 'turn_rr.toml'
    case.write_text(
        'name = "turn_rr"\n'
        '[design]\ncavitator_diameter = 0.08\nspeed = 78.0\n'
        '[design_variables.cavitator_diameter]\nlower = 0.02\nupper = 0.10\n'
        '[design_variables.speed]\nlower = 76.0\nupper = 200.0\n'
        '[constraints]\nconfigurational = true\nturn = { load_factor = 2.0 }\n'
        '[driver]\nname = "RandomRestart"\nmax_samples = 4\nmaxiter = 200\ntol = 1e-10\n'
    )
    out = tmp_path / 'out'
    mpirun(['run', str(case), '--out', str(out), '--quiet', '--n2-dir', str(tmp_path)], timeout=600)
    s = json.loads((out / 'summary.json').read_text())
    assert s['success'] and s['mpi']['ranks'] == 2
    assert s['sensitivities']['dD_dn_m'] is not None
