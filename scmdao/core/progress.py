"""
The progress of a run as a person follows it: live status lines, or a plain line now and then.

A `Display` shows the tasks of a run that are running now, one line each: a study's stage (its
evaluations, failed ones, best feasible objective, worst violation, elapsed time and what is
left of its budget), a map's points, a front's or a sweep's runs. Where it writes decides how:

- a terminal: each running task is one live line, redrawn in place (with ``rich``), and a task
  that ends leaves one summary line;
- anything else (a pipe, a file, a CI log): a plain status line at most every ``every`` seconds
  (5 s; once the run is older than six times that, every sixth of its age: a run of 20 min
  prints about 30 such lines, one of a day about 60), and the same summary line when a task
  ends.

``verbose`` also prints the lines given to `Display.line` (a study's line per driver
iteration); in a pipe these then replace the periodic status lines. The display only shows: the
run writes its full record (``run.log``, ``cases.sql``) whatever it shows.
"""

import math
import sys
import threading
import time


def format_time(seconds):
    """
    A duration as a person reads it: ``42 s``, ``3.5 min``, ``1.2 h``.

    Parameters
    ----------
    seconds : float
        The duration.

    Returns
    -------
    str
        The text (``?`` for a duration that is not a finite number).
    """
    if not math.isfinite(seconds):
        return '?'
    if seconds < 120:
        return f'{seconds:.0f} s'
    if seconds < 7200:
        return f'{seconds / 60:.1f} min'
    return f'{seconds / 3600:.1f} h'


class Task:
    """
    One running task of a `Display`: what it counts, its budget and what it found so far.

    Parameters
    ----------
    display : Display
        The display that shows it.
    name : str
        The task's label (``[c_active] search``).
    unit : str
        What it counts (``evaluations``, ``points``, ``runs``).
    total : int or None
        The budget of ``done`` (None: no budget).
    exact : bool
        True if the task spends its whole budget (a map's points: the time left is an estimate),
        False if it may end before (a search's samples, an optimizer's iterations: a bound).
    failed_label : str
        What the failed ones are called (``failed``; ``infeasible`` for a front's runs).

    Attributes
    ----------
    done, failed : int
        What it counted so far, and how many of those failed.
    budget : tuple or None
        ``(done, total, unit)`` of another budget than ``done`` (an optimizer's iterations,
        while the task counts evaluations); None for ``total``.
    notes : list of str
        What the status line adds (``best feasible range 1598.21``, ...).
    start : float
        ``time.perf_counter()`` at its start.
    """

    def __init__(
        self, display, name, unit='evaluations', total=None, exact=False, failed_label='failed'
    ):
        self.display = display
        self.name = name
        self.unit = unit
        self.total = total
        self.exact = exact
        self.failed_label = failed_label
        self.done = 0
        self.failed = 0
        self.budget = None
        self.notes = []
        self.start = time.perf_counter()
        self._end = None
        self._finished = False

    def update(self, done=None, failed=None, budget=None, notes=None):
        """
        Set what the task counted and found, and let the display show it.

        Parameters
        ----------
        done, failed : int or None
            The counts (None: unchanged).
        budget : tuple or None
            ``(done, total, unit)`` (None: unchanged).
        notes : list of str or None
            The status line's notes (None: unchanged).
        """
        with self.display.lock:
            if done is not None:
                self.done = done
            if failed is not None:
                self.failed = failed
            if budget is not None:
                self.budget = budget
            if notes is not None:
                self.notes = list(notes)
        self.display.tick()

    def elapsed(self):
        """Seconds since the task started (until it ended, once it has)."""
        return (self._end if self._end is not None else time.perf_counter()) - self.start

    def left(self):
        """
        The time left, as text: ``about 3.5 min left``, ``at most 3.5 min left``, or None.

        Returns
        -------
        str or None
            None without a budget or before the first count.
        """
        done, total = (self.done, self.total) if self.budget is None else self.budget[:2]
        if not total or not done:
            return None
        left = self.elapsed() / done * max(total - done, 0)
        return f'{"about" if self.exact else "at most"} {format_time(left)} left'

    def _counts(self, summary=False):
        """``12/30 samples``, ``143 evaluations, iteration 37/1000`` (a summary: no totals)."""
        if self.total and not summary:
            parts = [f'{self.done}/{self.total} {self.unit}']
        else:
            parts = [f'{self.done} {_plural(self.unit, self.done)}']
        if self.budget is not None:
            done, total, unit = self.budget
            if summary:
                parts.append(f'{done} {_plural(unit + "s", done)}')
            else:
                parts.append(f'{unit} {done}/{total}')
        return parts

    def status(self):
        """
        The live status line.

        Returns
        -------
        str
            ``<name>: <counts>, <elapsed>, <time left>; <failed>, <notes>``: what a person
            follows first comes first (a terminal cuts the line at its width).
        """
        with self.display.lock:
            first = [*self._counts(), format_time(self.elapsed())]
            left = self.left()
            if left:
                first.append(left)
            more = [f'{self.failed} {self.failed_label}', *self.notes]
        return f'{self.name}: {", ".join(first)}; {", ".join(more)}'

    def finish(self, result=None, notes=None, end=None):
        """
        End the task: its status line is replaced by one summary line.

        Parameters
        ----------
        result : str or None
            What it ended with (``Iteration limit reached``, ``feasible``), first in the line.
        notes : list of str or None
            The summary's notes (None: the status line's).
        end : float or None
            When it ended (``time.perf_counter()``; None: now), if that is known to be before
            (a stage whose end is seen at the next stage's first evaluation).

        A task ends once: a second call does nothing.
        """
        if self._finished:
            return
        self._finished = True
        with self.display.lock:
            self._end = time.perf_counter() if end is None else end
            parts = [*self._counts(summary=True), f'{self.failed} {self.failed_label}']
            parts += self.notes if notes is None else list(notes)
            parts.append(format_time(self.elapsed()))
        text = ', '.join(parts)
        self.display.remove(self, f'{self.name} done: {f"{result}; " if result else ""}{text}')


class Display:
    """
    Where the progress of a run goes: live lines in a terminal, plain lines elsewhere.

    Use it as a context manager around the run (the live lines are drawn between enter and
    exit). Tasks are made with `task` and ended with `Task.finish`.

    Parameters
    ----------
    stream : file-like or None
        Where to write (default ``sys.stdout`` at construction).
    verbose : bool
        Also print the lines given to `line` (every iteration of a study).
    live : bool or None
        Draw live lines (None: if ``stream`` is a terminal that can move its cursor).
    every : float
        Shortest interval between two plain status lines (s).

    Attributes
    ----------
    verbose : bool
        Whether `line` prints.
    live : bool
        Whether the lines are drawn live.
    lock : threading.Lock
        Held while a task's fields change or are read (the live lines are redrawn by a thread).
    """

    def __init__(self, stream=None, verbose=False, live=None, every=5.0):
        self.stream = stream if stream is not None else sys.stdout
        self.verbose = bool(verbose)
        self.every = float(every)
        self.lock = threading.Lock()
        self._tasks = []
        self._live = None
        self._console = None
        self._start = time.perf_counter()
        self._last = self._start
        if live is None:
            live = _is_terminal(self.stream)
        self.live = bool(live)

    # ------------------------------------------------------------------------------------------
    # lifetime

    def __enter__(self):
        self._start = self._last = time.perf_counter()
        if self.live:
            from rich.console import Console
            from rich.live import Live

            # the stream is a terminal: rich draws the running tasks' lines in place, and what
            # else is printed meanwhile (a warning on stderr) goes above them
            self._console = Console(file=self.stream, highlight=False, force_terminal=True)
            self._live = Live(
                get_renderable=self._render,
                console=self._console,
                refresh_per_second=2,
                transient=True,
            )
            self._live.start()
        return self

    def __exit__(self, *exc):
        if self._live is not None:
            self._live.stop()
            self._live = None
        self._tasks = []
        return False

    # ------------------------------------------------------------------------------------------
    # tasks and lines

    def task(self, name, unit='evaluations', total=None, exact=False, failed_label='failed'):
        """
        Start a task, shown on a line of its own below the running ones.

        Parameters
        ----------
        name : str
            Its label.
        unit : str
            What it counts.
        total : int or None
            Its budget.
        exact : bool
            True if it spends its whole budget (see `Task`).
        failed_label : str
            What its failed ones are called.

        Returns
        -------
        Task
            The task.
        """
        task = Task(self, name, unit, total, exact, failed_label)
        with self.lock:
            self._tasks.append(task)
        return task

    def remove(self, task, text=None):
        """
        Take a task off the running ones, and print ``text`` in its place.

        Parameters
        ----------
        task : Task
            The task.
        text : str or None
            Its summary line.
        """
        with self.lock:
            if task in self._tasks:
                self._tasks.remove(task)
        if self._live is not None:
            self._live.refresh()  # the live lines without it, before its summary is printed
        if text is not None:
            self.print(text)

    def line(self, text):
        """
        Print a line if the display is verbose (a study's line per driver iteration).

        Parameters
        ----------
        text : str
            The line, without its newline.
        """
        if self.verbose:
            self.print(text)

    def print(self, text):
        """
        Print one line that stays (above the live lines in a terminal).

        Parameters
        ----------
        text : str
            The line, without its newline.
        """
        if self._live is not None:
            from rich.text import Text

            # one line, however wide: the terminal folds it, rich adds no newline
            self._console.print(Text(text), soft_wrap=True)
        else:
            self.stream.write(text + '\n')
            self.stream.flush()
            self._last = time.perf_counter()

    def tick(self):
        """Print the plain status line if it is due (nothing in a terminal: a thread redraws)."""
        if self._live is not None or (self.verbose and not self.live):
            return
        now = time.perf_counter()
        if now - self._last < max(self.every, (now - self._start) / 6.0):
            return
        with self.lock:
            tasks = list(self._tasks)
        if tasks:
            self.stream.write(' | '.join(t.status() for t in tasks) + '\n')
            self.stream.flush()
            self._last = now

    def _render(self):
        from rich.console import Group
        from rich.text import Text

        with self.lock:
            tasks = list(self._tasks)
        return Group(*(Text(t.status(), no_wrap=True, overflow='ellipsis') for t in tasks))


def _plural(unit, n):
    """``evaluations`` or, for one, ``evaluation``."""
    return unit.removesuffix('s') if n == 1 else unit


class NullTask:
    """A task that shows nothing: that of a run without a display (or a quiet one)."""

    done = failed = 0
    total = None

    def update(self, **counts):
        """Show nothing."""

    def finish(self, *args, **kwargs):
        """Show nothing."""


def start_task(display, name, unit='evaluations', total=None, exact=False, failed_label='failed'):
    """
    `Display.task`, or a `NullTask` without a display.

    Parameters
    ----------
    display : Display or None
        The display.
    name, unit, total, exact, failed_label
        As `Display.task`.

    Returns
    -------
    Task or NullTask
        The task.
    """
    if display is None:
        return NullTask()
    return display.task(name, unit, total, exact, failed_label)


def _is_terminal(stream):
    """True if ``stream`` is a terminal whose lines can be redrawn (not TERM=dumb)."""
    import os

    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        return False
    return bool(tty) and os.environ.get('TERM', '') not in ('dumb', 'unknown')
