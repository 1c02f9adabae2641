"""An interrupted study keeps every recorded case, and --resume reaches the same optimum."""

import json
import os
import subprocess
import sys

import openmdao.api as om
import pytest

from scmdao.cli import main


@pytest.mark.integration
def test_kill_then_resume_gives_the_same_optimum(tmp_path, a1_study):
    out = tmp_path / 'a1'
    env = dict(os.environ, OPENMDAO_REPORTS='0')
    cmd = [
        sys.executable,
        '-m',
        'scmdao.cli',
        'run',
        'cases/a1_reduced.toml',
        '--out',
        str(out),
        '--quiet',
        '--n2-dir',
        str(tmp_path / 'n2'),
    ]
    # the study dies abruptly (os._exit: no cleanup, as under SIGKILL) after 15 recorded cases
    killer = (
        'import os, sys\n'
        'from openmdao.recorders.sqlite_recorder import SqliteRecorder\n'
        'orig = SqliteRecorder.record_iteration_driver\n'
        'count = [0]\n'
        'def record(self, *a, **k):\n'
        '    orig(self, *a, **k)\n'
        '    count[0] += 1\n'
        '    if count[0] == 15:\n'
        '        os._exit(9)\n'
        'SqliteRecorder.record_iteration_driver = record\n'
        'from scmdao.cli import main\n'
        'sys.exit(main(sys.argv[1:]))\n'
    )
    proc = subprocess.run(
        [sys.executable, '-c', killer, *cmd[3:]],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    assert proc.returncode == 9
    assert not (out / 'summary.json').exists(), 'the run finished before it could be killed'
    # every case recorded before the kill is readable
    killed = om.CaseReader(str(out / 'cases.sql')).list_cases('driver', out_stream=None)
    assert len(killed) == 15

    assert main([*cmd[3:], '--resume']) == 0
    resumed = json.loads((out / 'summary.json').read_text())
    assert resumed['success']
    assert resumed['resumed_from']['file'] == 'cases.part1.sql'
    # the interrupted run's cases are still there, untouched
    part = om.CaseReader(str(out / 'cases.part1.sql')).list_cases('driver', out_stream=None)
    assert part == killed

    # the uninterrupted run: the session's A1 study
    ref = json.loads((a1_study.out / 'summary.json').read_text())
    assert ref['status'] == 'complete'
    assert resumed['performance']['range_m'] == pytest.approx(
        ref['performance']['range_m'], rel=1e-6
    )
    for k, v in ref['design'].items():
        assert resumed['design'][k] == pytest.approx(v, rel=1e-4, abs=1e-6)


def test_resume_without_a_recorder_is_refused(tmp_path, capsys):
    assert (
        main(
            [
                'run',
                'cases/a1_reduced.toml',
                '--out',
                str(tmp_path / 'none'),
                '--resume',
                '--quiet',
                '--n2-dir',
                str(tmp_path / 'n2'),
            ]
        )
        == 2
    )
    assert 'no recorder file' in capsys.readouterr().err
