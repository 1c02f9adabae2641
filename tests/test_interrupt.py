"""
SIGINT and SIGTERM stop a run within seconds, keep every recorded case and say so; --resume goes on.

Two runs into one directory: the second is refused, naming the first, and the first completes.
"""

import json
import shutil
import signal
import subprocess
import sys
import time

import openmdao.api as om
import pytest

from tests.cli import ENV, run_here, run_process

pytestmark = pytest.mark.integration  # processes, signals and whole runs

A1 = 'cases/a1_reduced.toml'

# Runs the CLI with the driver's recorder patched: after the AT-th recorded case (or as the
# SOLVE_AT-th maneuver solve starts) the process sends itself SIGNAL (a deterministic point for
# the signal), and each record sleeps SLEEP s (a run long enough to be caught by another).
MARK = 'scmdao-test: a maneuver solve starts'
HOOK = f"""
MARK = {MARK!r}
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
# SOLVE_AT=n: the signal arrives as the n-th maneuver solve starts (inside a point's evaluation)
from scmdao.maneuver.transcription import ManeuverNLP
solve, solves = ManeuverNLP.solve, [0]
def solve_hooked(self, *a, **k):
    solves[0] += 1
    if solves[0] == int(os.environ.get('SOLVE_AT', '0')):
        os.kill(os.getpid(), getattr(signal, sig))
    if solves[0] == int(os.environ.get('SOLVE_MARK', '0')):
        print(MARK, file=sys.stderr, flush=True)  # SOLVE_MARK=n: say the n-th solve starts
    return solve(self, *a, **k)
ManeuverNLP.solve = solve_hooked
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


def n_cases(path):
    return len(om.CaseReader(str(path)).list_cases('driver', recurse=False, out_stream=None))


@pytest.mark.parametrize('sig, code', [('SIGINT', 130), ('SIGTERM', 143)])
def test_signal_during_study_keeps_cases_and_resume_reaches_the_optimum(
    sig, code, tmp_path, a1_study
):
    out, n2 = tmp_path / 'a1', tmp_path / 'n2'
    args = ['run', A1, '--out', out, '--quiet', '--n2-dir', n2]
    p = hooked(args, AT=12, SIGNAL=sig)
    _, err = p.communicate(timeout=300)
    assert p.returncode == code, err
    assert 'Traceback' not in err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'interrupted' and s['signal'] == sig
    assert s['n_recorded_cases'] == 12 == n_cases(out / 'cases.sql')
    assert len((out / 'run.log').read_text().splitlines()) == 12  # the log kept every line
    assert not (out / '.scmdao.lock').exists()

    resumed = run_here(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    r = json.loads((out / 'summary.json').read_text())
    assert r['status'] == 'complete' and r['success']
    assert r['resumed_from']['file'] == 'cases.part1.sql'
    assert n_cases(out / 'cases.part1.sql') == 12
    log = (out / 'run.log').read_text().splitlines()  # the resumed run's lines follow
    assert len(log) == 12 + n_cases(out / 'cases.sql')

    # the uninterrupted run: the session's A1 study
    ref = json.loads((a1_study.out / 'summary.json').read_text())
    assert ref['status'] == 'complete'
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
    """An external SIGINT during the cold IPOPT solve: exit 130 within seconds, no result."""
    import threading

    out = tmp_path / 'man'
    p = hooked(['maneuver', 'cases/nominal.toml', '--out', out], SOLVE_MARK=1)
    # the signal is sent as the solve starts (the hook says so on stderr): a fixed wait missed
    # it once the first call took 2.3 s, and the signal then came while the result was written
    lines, started = [], threading.Event()

    def read():  # all of stderr, in a thread, so that the wait for the mark has a deadline
        for line in p.stderr:
            lines.append(line)
            if MARK in line:
                started.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if not started.wait(timeout=120):
        p.kill()
        p.wait(timeout=60)
        pytest.fail(f'no solve started: exit {p.returncode}, stderr {"".join(lines)[-2000:]}')
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    p.stdout.read()  # stdout is small; read to its end so the process is never blocked on it
    p.wait(timeout=60)
    elapsed = time.perf_counter() - t0
    reader.join(timeout=60)
    err = ''.join(lines)
    print(f'scmdao maneuver exited {elapsed:.2f} s after SIGINT')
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
    second = run_process(*args, timeout=600)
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


# ---------------------------------------------------------------------------------------------
# SIGKILL, and resuming a map

# A map as cheap as one with failed and successful points can be: A1's variables at 6 points,
# the 40 deg maneuver on 8 intervals (about 7 s serially); d_c = 60 mm fails its maneuver
TINY = 'cases/a1_reduced.toml'
MAP = ['--grid', '2x3', '--x-range', '0.06,0.08', '--y-range', '78,90', '--quiet']


@pytest.fixture(scope='module')
def tiny_case(tmp_path_factory):
    text = open(TINY).read().replace('name = "a1_reduced"', 'name = "tiny_map"')
    text = text.replace(
        'configurational = true',
        'configurational = true\nmaneuver = { max_time = 5.5, heading_change_deg = 40.0, '
        'intervals = 8 }',
    )
    path = tmp_path_factory.mktemp('case') / 'tiny_map.toml'
    path.write_text(text)
    return path


@pytest.fixture(scope='module')
def tiny_map(tiny_case, tmp_path_factory):
    """The uninterrupted map: its directory."""
    out = tmp_path_factory.mktemp('ref') / 'map'
    p = run_here('map', tiny_case, *MAP, '--out', out)
    assert p.returncode == 0, p.stderr
    return out


def assert_same_map(out, ref):
    """Every grid value of the resumed map equals the uninterrupted one's; the max difference."""
    import numpy as np

    from scmdao.maps.reader import COMPARED_FIELDS, read_map

    a, b = read_map(out / 'cases.sql'), read_map(ref / 'cases.sql')
    assert (a['failed'] == b['failed']).all()
    assert [(f['sample'], f['kind']) for f in a['failures']] == [
        (f['sample'], f['kind']) for f in b['failures']
    ]
    worst = 0.0
    for k in (*COMPARED_FIELDS, 'maneuver_margin', 'mass'):
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        assert (np.isnan(x) == np.isnan(y)).all(), k
        ok = ~np.isnan(x)
        d = np.abs(x[ok] - y[ok]) / np.maximum(np.abs(y[ok]), 1e-300)
        worst = max(worst, float(d.max(initial=0.0)))
    for k in ('config_feasible', 'turn_feasible', 'feasible'):
        assert (a[k] == b[k]).all(), k
    assert worst <= 1e-12, worst
    s, r = (json.loads((d / 'map.json').read_text()) for d in (out, ref))
    assert s['status'] == 'complete' and s['best'] == r['best'] and s['n_failed'] == r['n_failed']
    print(f'largest relative difference to the uninterrupted map: {worst:.2e}')
    return worst


def cases_of(path):
    """Name -> (success, range, T_mocp) of every case of a recorder file (NaN as a string)."""
    cr = om.CaseReader(str(path))
    out = {}
    for n in cr.list_cases('driver', out_stream=None):
        c = cr.get_case(n)
        out[n] = (c.success, repr(float(c['range'][0])), repr(float(c['maneuver_time'][0])))
    return out


def test_sigint_during_a_map_then_resume_equals_the_uninterrupted_map(
    tiny_case, tiny_map, tmp_path
):
    out = tmp_path / 'map'
    args = ['map', tiny_case, *MAP, '--out', out]
    t0 = time.perf_counter()
    p = hooked(args, AT=2, SIGNAL='SIGINT')
    _, err = p.communicate(timeout=300)
    print(f'interrupted map exited after {time.perf_counter() - t0:.1f} s')
    assert p.returncode == 130, err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'interrupted' and s['n_recorded_points'] == 2
    assert '--resume' in s['resume']
    before = cases_of(out / 'cases.sql')
    assert len(before) == 2

    # a resume of another grid, or of another case, is refused and touches nothing
    other = run_here('map', tiny_case, *MAP[:1], '3x3', *MAP[2:], '--out', out, '--resume')
    assert other.returncode == 2 and 'grid' in other.stderr, other.stderr
    assert len(other.stderr.strip().splitlines()) == 1 and 'Traceback' not in other.stderr
    other = run_here('map', 'cases/b_active.toml', *MAP, '--out', out, '--resume')
    assert other.returncode == 2 and "holds case 'tiny_map'" in other.stderr, other.stderr
    assert cases_of(out / 'cases.sql') == before

    resumed = run_here(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    # the interrupted run's points are kept, untouched; the resumed run evaluated the others only
    assert cases_of(out / 'cases.part1.sql') == before
    assert len(cases_of(out / 'cases.sql')) == 4
    m = json.loads((out / 'map.json').read_text())
    assert m['resumed_from'] == {'n_points_recorded_before': 2, 'file': 'cases.part1.sql'}
    assert m['recorder_files'] == ['cases.part1.sql', 'cases.sql']
    assert_same_map(out, tiny_map)
    # and the plots read every part
    plot = run_here('plot', out / 'cases.sql', '--out', tmp_path / 'plots')
    assert plot.returncode == 0, plot.stderr
    assert len(list((tmp_path / 'plots').glob('map_*.png'))) == 3


def test_sigkill_during_a_map_then_resume_equals_the_uninterrupted_map(
    tiny_case, tiny_map, tmp_path
):
    out = tmp_path / 'map'
    args = ['map', tiny_case, *MAP, '--out', out]
    p = hooked(args, AT=3, SIGNAL='SIGKILL')
    p.communicate(timeout=300)
    assert p.returncode == -signal.SIGKILL
    # sqlite commits each case: the 3 points recorded before the kill are readable
    before = cases_of(out / 'cases.sql')
    assert len(before) == 3
    assert not (out / 'summary.json').exists() and not (out / 'map.json').exists()
    assert json.loads((out / '.scmdao.lock').read_text())['pid'] == p.pid

    resumed = run_here(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    assert 'taking over the lock' in resumed.stderr
    assert cases_of(out / 'cases.part1.sql') == before
    assert len(cases_of(out / 'cases.sql')) == 3
    assert_same_map(out, tiny_map)
    assert not (out / '.scmdao.lock').exists()


def test_sigkill_during_a_study_then_resume_reaches_the_optimum(tmp_path, a1_study):
    out, n2 = tmp_path / 'a1', tmp_path / 'n2'
    args = ['run', A1, '--out', out, '--quiet', '--n2-dir', n2]
    # a complete run first, in the same directory (a copy of the session's A1 study): the killed
    # run must not leave its summary
    shutil.copytree(a1_study.out, out)
    ref = json.loads((out / 'summary.json').read_text())
    assert ref['status'] == 'complete'

    p = hooked(args, AT=12, SIGNAL='SIGKILL')
    p.communicate(timeout=300)
    assert p.returncode == -signal.SIGKILL
    assert not (out / 'summary.json').exists()
    assert n_cases(out / 'cases.sql') == 12
    assert json.loads((out / '.scmdao.lock').read_text())['pid'] == p.pid

    resumed = run_here(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    assert 'taking over the lock' in resumed.stderr
    r = json.loads((out / 'summary.json').read_text())
    assert r['status'] == 'complete' and r['success']
    assert r['resumed_from']['file'] == 'cases.part1.sql'
    assert n_cases(out / 'cases.part1.sql') == 12
    # the killed run's lines, then the resumed run's: SIGKILL cannot wait for the log, which
    # may miss the line of the case being recorded (here the 12th: the kill follows its commit)
    log = (out / 'run.log').read_text().splitlines()
    assert len(log) in (11 + n_cases(out / 'cases.sql'), 12 + n_cases(out / 'cases.sql'))
    rel = abs(r['performance']['range_m'] - ref['performance']['range_m']) / abs(
        ref['performance']['range_m']
    )
    print(f'resumed range {r["performance"]["range_m"]!r} m, relative difference {rel:.2e}')
    assert rel <= 1e-6
    for k, v in ref['design'].items():
        assert r['design'][k] == pytest.approx(v, rel=1e-4, abs=1e-6)
    assert not (out / '.scmdao.lock').exists()


def test_a_point_stopped_by_sigint_is_not_recorded_and_resume_evaluates_it(
    tiny_case, tiny_map, tmp_path
):
    """The signal stops a point's maneuver solve: that point is not recorded (not as failed)."""
    out = tmp_path / 'map'
    args = ['map', tiny_case, *MAP, '--out', out]
    ref = cases_of(tiny_map / 'cases.sql')
    p = hooked(args, SOLVE_AT=4, SIGNAL='SIGINT')
    _, err = p.communicate(timeout=300)
    assert p.returncode == 130, err
    before = cases_of(out / 'cases.sql')
    assert 0 < len(before) < 6
    # every point recorded is the uninterrupted map's, success flag and values alike
    assert before == {n: ref[n] for n in before}
    s = json.loads((out / 'summary.json').read_text())
    assert s['n_recorded_points'] == len(before)
    resumed = run_here(*args, '--resume')
    assert resumed.returncode == 0, resumed.stderr
    assert cases_of(out / 'cases.part1.sql') == before
    assert_same_map(out, tiny_map)
