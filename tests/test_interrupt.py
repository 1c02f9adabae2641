"""
SIGINT and SIGTERM stop a run within seconds, keep every recorded case and say so; --resume goes on.

Two runs into one directory: the second is refused, naming the first, and the first completes.
"""

import json
import os
import signal
import subprocess
import sys
import time

import openmdao.api as om
import pytest

ENV = dict(os.environ, OPENMDAO_REPORTS='0')
A1 = 'cases/a1_reduced.toml'

# Runs the CLI with the driver's recorder patched: after the AT-th recorded case the process
# sends itself SIGNAL (a deterministic point for the signal), and each record sleeps SLEEP s
# (a run long enough to be caught by another).
HOOK = """
import os, signal, sys, time
from openmdao.recorders.sqlite_recorder import SqliteRecorder
orig = SqliteRecorder.record_iteration_driver
count = [0]
at, sig = int(os.environ.get('AT', '0')), os.environ.get('SIGNAL')
sleep = float(os.environ.get('SLEEP', '0'))
def record(self, *a, **k):
    orig(self, *a, **k)
    count[0] += 1
    time.sleep(sleep)
    if count[0] == at:
        os.kill(os.getpid(), getattr(signal, sig))
SqliteRecorder.record_iteration_driver = record
from scmdao.cli import main
sys.exit(main(sys.argv[1:]))
"""


def hooked(args, **env):
    return subprocess.Popen(
        [sys.executable, '-c', HOOK, *map(str, args)],
        env=dict(ENV, **{k: str(v) for k, v in env.items()}),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def run_cli(*args):
    return subprocess.run(
        [sys.executable, '-m', 'scmdao.cli', *map(str, args)],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=600,
    )


def n_cases(path):
    return len(om.CaseReader(str(path)).list_cases('driver', recurse=False, out_stream=None))


@pytest.mark.parametrize('sig, code', [('SIGINT', 130), ('SIGTERM', 143)])
def test_signal_during_study_keeps_cases_and_resume_reaches_the_optimum(sig, code, tmp_path):
    out, n2 = tmp_path / 'a1', tmp_path / 'n2'
    args = ['run', A1, '--out', out, '--quiet', '--n2-dir', n2]
    p = hooked(args, AT=12, SIGNAL=sig)
    _, err = p.communicate(timeout=300)
    assert p.returncode == code, err
    assert 'Traceback' not in err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'interrupted' and s['signal'] == sig
    assert s['n_recorded_cases'] == 12 == n_cases(out / 'cases.sql')
    assert not (out / '.scmdao.lock').exists()

    resumed = run_cli(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    r = json.loads((out / 'summary.json').read_text())
    assert r['status'] == 'complete' and r['success']
    assert r['resumed_from']['file'] == 'cases.part1.sql'
    assert n_cases(out / 'cases.part1.sql') == 12

    full = run_cli('run', A1, '--out', tmp_path / 'full', '--quiet', '--n2-dir', n2)
    assert full.returncode == 0, full.stderr
    ref = json.loads((tmp_path / 'full' / 'summary.json').read_text())
    # SLSQP's tol is 1e-10 on the scaled objective (range / 1e4 m)
    assert abs(r['performance']['range_m'] - ref['performance']['range_m']) < 1e-3
    for k, v in ref['design'].items():
        assert r['design'][k] == pytest.approx(v, rel=1e-4, abs=1e-6)


def test_sigint_during_a_map_keeps_every_point(tmp_path):
    out = tmp_path / 'map'
    args = ['map', 'cases/b_active.toml', '--grid', '2x2', '--out', out, '--quiet']
    p = hooked(args, AT=1, SIGNAL='SIGINT')
    _, err = p.communicate(timeout=600)
    assert p.returncode == 130, err
    assert 'Traceback' not in err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'interrupted' and s['n_points'] == 4
    assert s['n_recorded_points'] == 1 == n_cases(out / 'cases.sql')
    assert not (out / 'map.json').exists()
    assert not (out / '.scmdao.lock').exists()


def test_sigint_stops_a_maneuver_solve_within_seconds(tmp_path):
    """An external SIGINT during the cold IPOPT solves: exit 130 within seconds, no result."""
    out = tmp_path / 'man'
    p = subprocess.Popen(
        [sys.executable, '-m', 'scmdao.cli', 'maneuver', 'cases/nominal.toml', '--out', out],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4.0)
    if p.poll() is not None:
        pytest.skip('the maneuver finished before the signal')
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    elapsed = time.perf_counter() - t0
    assert p.returncode == 130, err
    assert 'Traceback' not in err
    assert elapsed < 10.0
    assert not (out / 'maneuver.json').exists()


def test_two_runs_into_one_directory(tmp_path):
    out, n2 = tmp_path / 'a1', tmp_path / 'n2'
    args = ['run', A1, '--out', out, '--quiet', '--n2-dir', n2]
    first = hooked(args, SLEEP=0.15)
    for _ in range(300):
        if (out / '.scmdao.lock').exists() and (out / 'cases.sql').exists():
            break
        time.sleep(0.1)
    second = run_cli(*args)
    assert second.returncode == 2
    assert 'Traceback' not in second.stderr
    assert len(second.stderr.strip().splitlines()) == 1
    assert 'in use by another run' in second.stderr and f'pid {first.pid}' in second.stderr
    _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'complete' and s['success']
    assert n_cases(out / 'cases.sql') >= s['n_driver_iterations']
    assert not (out / '.scmdao.lock').exists()
