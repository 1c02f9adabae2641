"""The progress display (`scmdao.core.progress`): plain lines in a pipe, live in a terminal."""

import io

import pytest

from scmdao.core import progress
from scmdao.core.progress import Display, format_time, start_task


class Clock:
    """A clock the test moves: `time.perf_counter` of the display."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(progress.time, 'perf_counter', c)
    return c


def test_format_time():
    assert format_time(42.4) == '42 s'
    assert format_time(210.0) == '3.5 min'
    assert format_time(4 * 3600.0) == '4.0 h'
    assert format_time(float('nan')) == '?'


def _status_lines(text):
    return [ln for ln in text.splitlines() if ' done:' not in ln]


def test_a_pipe_gets_a_status_line_every_5_s_at_most_and_fewer_as_the_run_ages(clock):
    out = io.StringIO()
    stamps = []
    with Display(stream=out) as display:
        task = display.task('[c] search', 'samples', total=20000, exact=True)
        for k in range(20000):  # 20,000 evaluations of 50 ms: 1,000 s
            clock.now += 0.05
            before = out.getvalue().count('\n')
            task.update(done=k + 1)
            if out.getvalue().count('\n') > before:
                stamps.append(clock.now)
        task.finish('feasible')
    lines = out.getvalue().splitlines()
    status = _status_lines(out.getvalue())
    assert len(status) == len(stamps)
    gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    assert min(gaps) >= 5.0 - 1e-9
    # 1,000 s at one line per 5 s would be 200 lines; every sixth of the age after 30 s: ~29
    assert 20 <= len(status) <= 32, len(status)
    assert lines[-1].startswith('[c] search done: feasible; 20000 samples, 0 failed')
    assert 'about' in status[0] and 'left' in status[0]  # a budget the task spends: an estimate


def test_a_task_ends_with_one_summary_line(clock):
    out = io.StringIO()
    with Display(stream=out) as display:
        task = display.task('[c] unconstrained')
        clock.now += 1.0
        task.update(done=3, failed=1, budget=(2, 1000, 'iteration'), notes=['best range 5'])
        task.finish('Iteration limit reached')
        task.finish('again')  # a task ends once
    assert out.getvalue().splitlines() == [
        '[c] unconstrained done: Iteration limit reached; 3 evaluations, 2 iterations, '
        '1 failed, best range 5, 1 s'
    ]


def test_the_status_line_says_what_is_left_of_a_budget(clock):
    display = Display(stream=io.StringIO())
    search = display.task('[c] search', 'samples', total=30)  # may stop at the first feasible
    clock.now += 10.0
    search.update(done=10, notes=['no feasible point yet'])
    assert search.status() == (
        '[c] search: 10/30 samples, 10 s, at most 20 s left; 0 failed, no feasible point yet'
    )
    optimizer = display.task('[c] restricted')
    clock.now += 30.0
    optimizer.update(done=40, budget=(5, 100, 'iteration'))
    assert optimizer.status().startswith(
        '[c] restricted: 40 evaluations, iteration 5/100, 30 s, at most 9.5 min left;'
    )
    bare = display.task('[c] check')
    assert 'left' not in bare.status()


def test_verbose_prints_every_line_and_no_status_lines_in_a_pipe(clock):
    quiet, loud = io.StringIO(), io.StringIO()
    for stream, verbose in ((quiet, False), (loud, True)):
        with Display(stream=stream, verbose=verbose) as display:
            task = display.task('[c] search')
            for k in range(100):
                clock.now += 1.0
                display.line(f'iter {k}')
                task.update(done=k + 1)
            task.finish()
    assert not any(ln.startswith('iter') for ln in quiet.getvalue().splitlines())
    assert len(_status_lines(quiet.getvalue())) >= 5
    assert _status_lines(loud.getvalue()) == [f'iter {k}' for k in range(100)]
    assert loud.getvalue().splitlines()[-1].startswith('[c] search done:')


def test_no_display_no_output():
    task = start_task(None, 'anything', total=3)
    task.update(done=1)
    task.finish('done')  # a quiet run: nothing to show, nothing raised


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self):
        return True


def test_a_terminal_gets_live_lines_that_leave_only_the_summaries(monkeypatch):
    monkeypatch.setenv('TERM', 'xterm')
    out = Terminal()
    display = Display(stream=out)
    assert display.live
    with display:
        for stage in ('unconstrained', 'check', 'search'):
            task = display.task(f'[c] {stage}')
            for k in range(50):
                task.update(done=k + 1)
            display._live.refresh()  # a redraw of the live line, as rich's thread makes them
            task.finish('feasible')
    text = out.getvalue()
    assert '[c] search: 50 evaluations' in text  # the live line was drawn
    # the live line is redrawn in place (carriage return, erase): only the summaries end lines
    lines = [ln for ln in text.split('\n') if ln.strip()]
    assert len(text.split('\n')) - 1 == 3, repr(text)
    assert all(' done: feasible; 50 evaluations' in ln for ln in lines[:3])


def test_a_dumb_terminal_or_a_pipe_gets_plain_lines(monkeypatch):
    monkeypatch.setenv('TERM', 'dumb')
    assert not Display(stream=Terminal()).live
    monkeypatch.setenv('TERM', 'xterm')
    assert not Display(stream=io.StringIO()).live


def test_a_task_ended_before_it_is_seen_to_end_says_its_own_time(clock):
    out = io.StringIO()
    with Display(stream=out) as display:
        task = display.task('[c] unconstrained')
        clock.now += 30.0
        task.update(done=1)
        end = clock.now
        clock.now += 500.0  # the next stage's first evaluation, a long one
        task.finish(end=end)
    assert out.getvalue().splitlines()[-1].endswith('done: 1 evaluation, 0 failed, 30 s')
