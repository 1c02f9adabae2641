"""
A full disk loses nothing: every case written stays readable, summaries are whole or absent, and
the command says so in one line with exit status 4.

The fast tests inject the fault (sqlite's ``database or disk is full``, ``OSError`` ENOSPC) where
the recorder, the summaries and the plots write; the integration test runs a study on a 2 MB
file system (a tmpfs, mounted where the machine lets the tests mount one, as root on CI).
"""

import errno
import json
import shutil
import sqlite3
import subprocess
import sys

import openmdao.api as om
import pytest
from openmdao.recorders.sqlite_recorder import SqliteRecorder

from scmdao.core import output
from scmdao.core.output import DiskFull, is_disk_full, write_final, write_text_atomic
from tests.cli import ENV, run_here

A1 = 'cases/a1_reduced.toml'
FULL = 'database or disk is full'


def n_cases(path):
    return len(om.CaseReader(str(path)).list_cases('driver', recurse=False, out_stream=None))


def one_line(p, code=4):
    """Exit ``code``, one line on stderr, no traceback; the line."""
    assert p.returncode == code, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in p.stderr, p.stderr
    return lines[0]


def no_temporary_files(out):
    return [p.name for p in out.iterdir() if p.name.endswith('.tmp') or p.name.startswith('.')]


@pytest.fixture
def disk_full_after(monkeypatch):
    """Make the recorder's disk fill up after ``n`` driver cases (a call sets ``n``)."""

    def arm(n):
        orig, count = SqliteRecorder.record_iteration_driver, [0]

        def record(self, *args, **kwargs):
            if count[0] >= n:
                raise sqlite3.OperationalError(FULL)
            orig(self, *args, **kwargs)
            count[0] += 1

        monkeypatch.setattr(SqliteRecorder, 'record_iteration_driver', record)

    return arm


def test_what_counts_as_a_full_disk():
    assert is_disk_full(sqlite3.OperationalError(FULL))
    assert is_disk_full(OSError(errno.ENOSPC, 'No space left on device'))
    assert is_disk_full(OSError(errno.EDQUOT, 'Disk quota exceeded'))
    assert not is_disk_full(sqlite3.OperationalError('no such table: metadata'))
    assert not is_disk_full(OSError(errno.EACCES, 'Permission denied'))


def test_a_study_whose_disk_fills_keeps_its_cases_and_says_so(disk_full_after, tmp_path):
    disk_full_after(3)
    out = tmp_path / 'a1'
    p = run_here('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2')
    line = one_line(p)
    assert line.startswith('scmdao: disk full') and 'the 3 cases recorded are kept' in line
    assert f'--out {out} --resume' in line
    assert n_cases(out / 'cases.sql') == 3
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'disk_full' and s['n_recorded_cases'] == 3 and not s['success']
    assert s['error'] == FULL and s['resume'].endswith('--resume')
    assert no_temporary_files(out) == []  # and the lock is gone


def test_then_resume_goes_on(disk_full_after, tmp_path, monkeypatch, a1_study):
    disk_full_after(3)
    out = tmp_path / 'a1'
    args = ('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2')
    assert run_here(*args).returncode == 4
    monkeypatch.undo()  # space freed
    p = run_here(*args, '--resume')
    assert p.returncode == 0, p.stderr
    s = json.loads((out / 'summary.json').read_text())
    assert s['success'] and s['resumed_from']['file'] == 'cases.part1.sql'
    assert s['performance']['range_m'] == pytest.approx(
        a1_study.summary['performance']['range_m'], rel=1e-6
    )


def test_a_disk_full_before_the_first_case_leaves_no_unreadable_recorder(tmp_path, monkeypatch):
    def startup(self, *args, **kwargs):
        raise sqlite3.OperationalError(FULL)

    monkeypatch.setattr(SqliteRecorder, 'startup', startup)
    out = tmp_path / 'a1'
    p = run_here('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2')
    line = one_line(p)
    assert 'no case was recorded' in line and '--resume' not in line  # nothing to resume
    assert not (out / 'cases.sql').exists()
    assert json.loads((out / 'summary.json').read_text())['status'] == 'disk_full'


def test_a_map_whose_disk_fills_keeps_its_points(disk_full_after, tmp_path):
    disk_full_after(1)
    out = tmp_path / 'map'
    grid = ('--grid', '2x2', '--quiet')
    p = run_here('map', 'cases/b_active.toml', *grid, '--out', out)
    line = one_line(p)
    assert 'the 1 points recorded are kept' in line and '--resume' in line
    assert n_cases(out / 'cases.sql') == 1
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'disk_full' and s['n_recorded_points'] == 1
    assert not (out / 'map.json').exists()


# ---------------------------------------------------------------------------------------------
# the summaries and the plots


def enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, 'No space left on device')


def test_a_summary_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    path = tmp_path / 'summary.json'
    write_text_atomic(path, '{"old": true}')
    monkeypatch.setattr(output.os, 'fsync', enospc)
    with pytest.raises(OSError, match='No space'):
        write_text_atomic(path, '{"new": true}')
    assert path.read_text() == '{"old": true}'
    assert [p.name for p in tmp_path.iterdir()] == ['summary.json']


def test_a_full_disk_at_the_summary_writes_no_summary(tmp_path, monkeypatch):
    monkeypatch.setattr(output.os, 'fsync', enospc)
    done = []
    with pytest.raises(DiskFull, match='summary.json not written'):
        write_final(tmp_path, [(tmp_path / 'summary.json', '{}')], list, [], 'remake', done)
    assert list(tmp_path.iterdir()) == [] and done == []


def test_a_full_disk_at_the_plots_keeps_the_final_summary(tmp_path, monkeypatch):
    def plots():
        (tmp_path / 'a.png').write_bytes(b'png')
        enospc()

    done = []
    files = [(tmp_path / 'summary.json', '{"success": true}'), (tmp_path / 'report.md', '# r')]
    with pytest.raises(DiskFull, match='summary.json is complete and final'):
        write_final(tmp_path, files, plots, ['a.png', 'b.png'], 'scmdao plot X', done)
    assert done == [tmp_path / 'summary.json']
    assert json.loads((tmp_path / 'summary.json').read_text()) == {'success': True}
    note = json.loads((tmp_path / 'plots.json').read_text())
    assert note['status'] == 'disk_full' and note['missing'] == ['b.png']
    assert note['remake'] == 'scmdao plot X'


def test_plot_on_a_full_disk_says_so_in_one_line(a1_study, tmp_path, monkeypatch):
    import matplotlib.figure

    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig', enospc)
    p = run_here('plot', a1_study.out / 'cases.sql', '--out', tmp_path / 'plots')
    assert one_line(p) == 'scmdao: disk full: cannot write: No space left on device'
    assert list((tmp_path / 'plots').iterdir()) == []  # no half-written plot


# ---------------------------------------------------------------------------------------------
# a real full disk: a 2 MB tmpfs


@pytest.fixture
def small_disk(tmp_path):
    """A 2 MB tmpfs (skipped where the tests may not mount one); yields a function to fill it."""
    mnt = tmp_path / 'small'
    mnt.mkdir()
    r = subprocess.run(
        ['mount', '-t', 'tmpfs', '-o', 'size=2m', 'tmpfs', str(mnt)],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        pytest.skip(f'cannot mount a 2 MB tmpfs here ({r.stderr.strip() or r.returncode})')

    def leave(free_kb):
        """Fill the file system but ``free_kb`` kB."""
        for p in mnt.iterdir():
            shutil.rmtree(p) if p.is_dir() else p.unlink()
        avail = shutil.disk_usage(mnt).free // 1024
        (mnt / 'filler').write_bytes(b'\0' * max(0, avail - free_kb) * 1024)
        return mnt

    try:
        yield leave
    finally:
        subprocess.run(['umount', str(mnt)], check=False)


@pytest.mark.integration
def test_a_study_on_a_full_file_system(small_disk, a1_study, tmp_path):
    size = (a1_study.out / 'cases.sql').stat().st_size // 1024
    # the summary carries the figures' data (the cavities: about 110 kB for A1)
    summary = (a1_study.out / 'summary.json').stat().st_size // 1024
    # free space: none (the lock), the recorder's set-up, a part of its cases (its metadata are
    # about half of it), all but the plots
    levels = (
        (0, 'lock'),
        (40, 'setup'),
        (4 * size // 5, 'cases'),
        (size + summary + 80, 'plots'),
    )
    for free, where in levels:
        out = small_disk(free) / 'a1'
        p = subprocess.run(
            [sys.executable, '-m', 'scmdao.cli', 'run', A1, '--out', out, '--quiet']
            + ['--n2-dir', tmp_path / 'n2'],
            env=ENV,
            capture_output=True,
            text=True,
            timeout=300,
        )
        line = one_line(p)
        print(f'{free} kB free ({where}): {line}')
        assert line.startswith('scmdao: disk full'), line
        assert (out / 'cases.sql').exists() == (where in ('cases', 'plots'))
        if (out / 'cases.sql').exists():  # every case written is readable
            n = n_cases(out / 'cases.sql')
            assert n > 0 and (where != 'cases' or f'the {n} cases recorded' in line)
        if (out / 'summary.json').exists():  # whole
            s = json.loads((out / 'summary.json').read_text())
            assert s['status'] == ('complete' if where == 'plots' else 'disk_full')
        assert not out.exists() or no_temporary_files(out) == []
    assert where == 'plots' and s['success'] and 'complete and final' in line
