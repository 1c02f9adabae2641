"""
A finished result is final: once ``summary.json`` says success, a signal may stop the plots but
never rewrites it; ``plots.json`` and one line on stderr say what the signal stopped.
"""

import json
import os
import signal
import subprocess
import sys

import pytest

from scmdao.core.interrupt import RunInterrupted, deferred, interruptible
from scmdao.core.output import PLOTS_NOTE, write_final
from scmdao.problem import plots
from tests.cli import ENV, run_here

A1 = 'cases/a1_reduced.toml'


def kill_self(sig=signal.SIGTERM):
    os.kill(os.getpid(), sig)


def test_a_signal_in_a_deferred_block_is_raised_at_its_end():
    steps = []
    with pytest.raises(RunInterrupted) as err, interruptible():
        with deferred():
            kill_self()
            steps.append('after the signal')
        steps.append('never')
    assert steps == ['after the signal'] and err.value.signum == signal.SIGTERM


def test_a_deferred_block_of_a_run_already_stopping_raises_nothing_more():
    with pytest.raises(RunInterrupted), interruptible():
        try:
            kill_self(signal.SIGINT)
        except RunInterrupted:
            with deferred():  # what a stopping run writes: a second signal does not stop it
                kill_self()
            raise


def test_a_signal_during_the_plots_keeps_the_result_and_notes_the_plots(tmp_path):
    def plots():
        (tmp_path / 'a.png').write_bytes(b'png')
        kill_self()

    done, summary = [], tmp_path / 'summary.json'
    with pytest.raises(RunInterrupted) as err, interruptible():
        write_final(
            tmp_path, [(summary, '{"success": true}')], plots, ['a.png', 'b.png'], 'X', done
        )
    assert err.value.final and done == [summary]
    assert json.loads(summary.read_text()) == {'success': True}
    note = json.loads((tmp_path / PLOTS_NOTE).read_text())
    assert note == {
        'status': 'interrupted',
        'reason': 'interrupted by SIGTERM',
        'missing': ['b.png'],
        'remake': 'X',
    }
    assert 'complete and final' in err.value.detail


def test_a_signal_while_the_result_is_written_lets_it_be_written_whole(tmp_path, monkeypatch):
    from scmdao.core import output

    write = output.write_text_atomic

    def write_and_signal(path, text):
        if path.name == 'summary.json':
            kill_self()  # between the summary and the report
        write(path, text)

    monkeypatch.setattr(output, 'write_text_atomic', write_and_signal)
    files = [(tmp_path / 'summary.json', '{}'), (tmp_path / 'report.md', '# r')]
    done = []
    with pytest.raises(RunInterrupted) as err, interruptible():
        write_final(tmp_path, files, list, ['a.png'], 'X', done)
    assert err.value.final and done
    assert (tmp_path / 'summary.json').read_text() == '{}'
    assert (tmp_path / 'report.md').read_text() == '# r'
    assert json.loads((tmp_path / PLOTS_NOTE).read_text())['missing'] == ['a.png']


def test_a_study_whose_plots_a_signal_stops_keeps_its_summary(tmp_path, monkeypatch, a1_study):
    draw = plots.plot_history

    def stopped(*args, **kwargs):
        kill_self()
        return draw(*args, **kwargs)

    monkeypatch.setattr(plots, 'plot_history', stopped)
    out = tmp_path / 'a1'
    p = run_here('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2')
    assert p.returncode == 143, p.stderr
    line = p.stderr.strip()
    assert len(line.splitlines()) == 1 and 'Traceback' not in line, line
    assert 'interrupted by SIGTERM' in line and 'complete and final' in line
    assert f'scmdao plot {out / "cases.sql"}' in line
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'complete' and s['success']
    assert s['design'] == a1_study.summary['design']
    assert (out / 'report.md').is_file()
    note = json.loads((out / PLOTS_NOTE).read_text())
    assert note['status'] == 'interrupted'
    assert note['missing'] == ['history.png', 'configuration.png']
    assert not (out / 'history.png').exists() and not (out / '.scmdao.lock').exists()

    monkeypatch.undo()  # the note's command makes the plots
    assert run_here(*note['remake'].split()[1:]).returncode == 0
    assert (out / 'history.png').is_file() and (out / 'configuration.png').is_file()


def test_a_plotting_error_is_noted_beside_the_summary(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError('no plots today')

    monkeypatch.setattr(plots, 'plot_configuration', broken)
    out = tmp_path / 'a1'
    p = run_here('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2')
    assert p.returncode == 0 and 'no plots today' in p.stderr
    note = json.loads((out / PLOTS_NOTE).read_text())
    assert note['status'] == 'failed' and note['missing'] == ['configuration.png']
    assert json.loads((out / 'summary.json').read_text())['success']


# A process of its own, SIGTERM sent from outside as the first plot starts
HOOK = """
import os, signal, sys, time
import scmdao.problem.plots as plots
draw = plots.plot_history
def slow(*args, **kwargs):
    print('scmdao-test: plotting', file=sys.stderr, flush=True)
    time.sleep(30)
    return draw(*args, **kwargs)
plots.plot_history = slow
from scmdao.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.integration
def test_sigterm_from_outside_during_the_plots_of_a_finished_study(tmp_path):
    out = tmp_path / 'a1'
    args = ['run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2']
    p = subprocess.Popen(
        [sys.executable, '-c', HOOK, *map(str, args)],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in p.stderr:
        if 'scmdao-test: plotting' in line:
            break
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143, err
    assert len(err.strip().splitlines()) == 1 and 'complete and final' in err, err
    s = json.loads((out / 'summary.json').read_text())
    assert s['status'] == 'complete' and s['success']
    assert json.loads((out / PLOTS_NOTE).read_text())['status'] == 'interrupted'


@pytest.mark.integration
def test_a_map_whose_plots_a_signal_stops_keeps_its_map_json(tmp_path, monkeypatch):
    from scmdao.maps import plots as map_plots

    draw = map_plots.plot_range_map

    def stopped(*args, **kwargs):
        kill_self(signal.SIGINT)
        return draw(*args, **kwargs)

    monkeypatch.setattr(map_plots, 'plot_range_map', stopped)
    out = tmp_path / 'map'
    p = run_here('map', 'cases/b_active.toml', '--grid', '2x2', '--out', out, '--quiet')
    assert p.returncode == 130, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and 'complete and final' in p.stderr
    m = json.loads((out / 'map.json').read_text())
    assert m['status'] == 'complete' and m['n_points'] == 4
    assert not (out / 'summary.json').exists()
    note = json.loads((out / PLOTS_NOTE).read_text())
    assert note['missing'] == ['map_range.png', 'map_maneuver_time.png', 'map_feasible.png']
