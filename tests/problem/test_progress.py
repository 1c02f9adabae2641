"""
What `scmdao run`, `map` and `front` print while they run, and the run log.

A reduced B case runs every stage of the random-restart strategy in seconds: the maneuver left
out, the turn at n = 2.6 (so that the optimum without it is not feasible and the search runs),
15 SLSQP iterations and 4 samples. Through ``scmdao.cli.main`` its stdout is not a terminal:
the plain lines of a pipe.
"""

import io
import json
import os
import re
from pathlib import Path

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import openmdao.api as om  # noqa: E402
import pytest  # noqa: E402

from scmdao.core.progress import Display  # noqa: E402
from tests.cli import run_here  # noqa: E402

#: An iteration's line: ``[case] iter   12  range = ...``.
ITERATION = re.compile(r'^\[[\w.+-]+\] iter +\d+  ')


def reduced_case(folder, name='b_stages', load_factor=2.6):
    """B-active without its maneuver, with short stages: every stage runs, in seconds."""
    text = Path('cases/b_active.toml').read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith('maneuver = {')]
    text = '\n'.join(lines) + '\n'
    for old, new in (
        ('name = "b_active"', f'name = "{name}"'),
        ('load_factor = 2.0', f'load_factor = {load_factor}'),
        ('max_samples = 30', 'max_samples = 4'),
        ('maxiter = 1000', 'maxiter = 15'),
    ):
        assert old in text, old
        text = text.replace(old, new)
    path = Path(folder) / f'{name}.toml'
    path.write_text(text)
    return path


def _iterations(text):
    """The iteration lines of a text."""
    return [ln for ln in text.splitlines() if ITERATION.match(ln)]


def _driver_cases(path):
    """The driver cases of our own recorder file, as an OpenMDAO user reads them."""
    cr = om.CaseReader(str(path))
    return cr.list_cases('driver', recurse=False, out_stream=None)


@pytest.fixture(scope='module')
def study(tmp_path_factory):
    """One run of the reduced case through the command line, its stdout a pipe."""
    root = tmp_path_factory.mktemp('progress')
    case = reduced_case(root)
    out = root / 'out'
    p = run_here('run', case, '--out', out, '--n2-dir', root / 'n2')
    assert p.returncode == 0, p.stderr
    return p, out


def test_a_run_in_a_pipe_prints_a_bounded_number_of_lines(study):
    p, out = study
    lines = p.stdout.splitlines()
    n = len(_driver_cases(out / 'cases.sql'))
    assert n > 30  # enough iterations that one line each would show
    assert not _iterations(p.stdout)
    # the stage summaries, at most a status line per 5 s, and the table
    assert len(lines) < 40, p.stdout
    assert 'range D (m)' in p.stdout and p.stderr == ''


def test_a_summary_line_per_stage(study):
    p, out = study
    stages = json.loads((out / 'summary.json').read_text())['stages']
    assert list(stages) == ['unconstrained', 'check', 'search', 'restricted', 'final']
    done = [ln for ln in p.stdout.splitlines() if ' done: ' in ln]
    assert [ln.split(' done: ')[0] for ln in done] == [f'[b_stages] {s}' for s in stages]
    for line, row in zip(done, stages.values(), strict=True):
        n = row['evaluations']
        assert f'; {n} evaluation' in line or f'; {n} sample' in line or f': {n} ' in line, line
    assert 'done: Iteration limit reached; 17 evaluations, 15 iterations, 0 failed' in done[0]
    assert 'done: feasible; ' in done[2] and 'best feasible range' in done[2]


def test_the_run_log_holds_one_line_per_recorded_iteration(study):
    _, out = study
    log = (out / 'run.log').read_text().splitlines()
    assert len(log) == len(_driver_cases(out / 'cases.sql'))
    assert all(ITERATION.match(ln) for ln in log)
    assert [int(ln.split()[2]) for ln in log] == list(range(1, len(log) + 1))


def test_verbose_prints_every_iteration_line(study, tmp_path):
    _, first = study
    case = reduced_case(tmp_path)
    out = tmp_path / 'out'
    p = run_here('run', case, '--out', out, '--n2-dir', tmp_path / 'n2', '--verbose')
    assert p.returncode == 0, p.stderr
    printed = _iterations(p.stdout)
    log = (out / 'run.log').read_text().splitlines()
    assert printed == log
    assert len(log) == len(_driver_cases(out / 'cases.sql'))

    def values(lines):  # the same run: the same iterations, only the times differ
        return [ln.rsplit(None, 2)[0] for ln in lines]

    assert values(log) == values((first / 'run.log').read_text().splitlines())
    assert sum(' done: ' in ln for ln in p.stdout.splitlines()) == 5


def test_quiet_prints_no_progress_and_still_logs(tmp_path):
    case = reduced_case(tmp_path, 'b_quiet', load_factor=2.0)  # feasible at the check
    out = tmp_path / 'out'
    p = run_here('run', case, '--out', out, '--n2-dir', tmp_path / 'n2', '--quiet')
    assert p.returncode == 0, p.stderr
    assert ' done: ' not in p.stdout and not _iterations(p.stdout)
    assert len((out / 'run.log').read_text().splitlines()) == len(_driver_cases(out / 'cases.sql'))
    assert p.stdout.startswith('## Performance')


def test_quiet_and_verbose_together_are_refused_in_one_line(tmp_path):
    p = run_here('run', 'cases/a1_reduced.toml', '--quiet', '--verbose', '--out', tmp_path / 'o')
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and '--verbose' in p.stderr


def test_the_python_api_prints_one_line_per_iteration_as_before(tmp_path, capsys):
    from scmdao.problem.case import load_case
    from scmdao.problem.study import run_study

    case = load_case(reduced_case(tmp_path, 'b_api', load_factor=2.0))
    run_study(case, tmp_path / 'out', n2_dir=None)
    printed = _iterations(capsys.readouterr().out)
    assert printed == (tmp_path / 'out' / 'run.log').read_text().splitlines()


@pytest.mark.integration
def test_a_map_shows_one_status_line_and_its_summary(tmp_path):
    out = tmp_path / 'map'
    ranges = ('--x-range', '0.075,0.08', '--y-range', '78,82')
    p = run_here('map', 'cases/b_active.toml', '--grid', '2x2', *ranges, '--out', out)
    assert p.returncode == 0, p.stderr
    done = [ln for ln in p.stdout.splitlines() if ' done: ' in ln]
    assert len(done) == 1 and re.match(r'\[b_active\] map done: 4 points, \d failed, ', done[0])
    assert len(p.stdout.splitlines()) < 12, p.stdout


def test_a_front_shows_its_runs(tmp_path):
    from scmdao.problem.case import load_case
    from scmdao.problem.front import run_front
    from tests.problem.test_front import Synthetic

    stream = io.StringIO()
    with Display(stream=stream) as display:
        run_front(
            load_case('cases/c_sweep.toml'),
            tmp_path,
            [3.0, 3.5, 6.0],
            run=Synthetic(),
            progress=display,
            refine=0,
        )
    lines = stream.getvalue().splitlines()
    # 3 limits both ways, then GlobalSearch at 3.0 s (which it cannot meet either)
    assert lines == ['[c_sweep] front done: 7 runs, 3 infeasible, 0 s'], lines


def run_in_terminal(args, timeout=600):
    """``python -m scmdao.cli ARGS`` with a pseudo-terminal of 100 columns: status, output."""
    import fcntl
    import select
    import struct
    import subprocess
    import sys
    import termios
    import time

    from tests.cli import ENV

    leader, follower = os.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack('HHHH', 40, 100, 0, 0))
    p = subprocess.Popen(
        [sys.executable, '-m', 'scmdao.cli', *map(str, args)],
        stdin=follower,
        stdout=follower,
        stderr=follower,
        env=dict(ENV, TERM='xterm-256color', COLUMNS='100'),
    )
    os.close(follower)
    chunks, end = [], time.monotonic() + timeout
    try:
        while time.monotonic() < end:
            ready, _, _ = select.select([leader], [], [], 1.0)
            if not ready:
                if p.poll() is not None:
                    break
                continue
            try:
                data = os.read(leader, 65536)
            except OSError:  # the terminal closed: the process ended
                break
            if not data:
                break
            chunks.append(data)
        p.wait(timeout=max(end - time.monotonic(), 1.0))
    finally:
        if p.poll() is None:
            p.kill()
        os.close(leader)
    return p.returncode, b''.join(chunks).decode('utf-8', 'replace')


@pytest.mark.integration
def test_a_run_in_a_terminal_redraws_one_line_per_stage(tmp_path):
    case = reduced_case(tmp_path)
    out = tmp_path / 'out'
    code, text = run_in_terminal(['run', case, '--out', out, '--n2-dir', tmp_path / 'n2'])
    assert code == 0, text
    # the live line is redrawn in place (carriage returns, erase-line); what stays is one
    # summary line per stage, the table and the last line
    lines = text.replace('\r\n', '\n').split('\n')
    assert '\x1b[2K' in text and '[b_stages] unconstrained: ' in text
    assert len(lines) - 1 < 25, text
    done = [ln.rsplit('\r', 1)[-1] for ln in lines if ' done: ' in ln]
    stages = json.loads((out / 'summary.json').read_text())['stages']
    assert [ln.split(' done: ')[0].split('[b_stages] ')[-1] for ln in done] == list(stages)
    assert not _iterations(text.replace('\r', '\n'))
    assert len((out / 'run.log').read_text().splitlines()) == len(_driver_cases(out / 'cases.sql'))
