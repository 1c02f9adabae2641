"""
A case recorder of a driver's progress: a line per iteration in ``run.log``, a status per stage.

The iteration lines (objective, worst constraint, time) are those `scmdao run --verbose`
prints; the stage's status goes to a `scmdao.core.progress.Display`.
"""

import sys
import time
import warnings
import weakref

import numpy as np
from openmdao.recorders.case_recorder import CaseRecorder

from scmdao.core.output import LineLog
from scmdao.core.violation import ViolationTable
from scmdao.drivers.openmdao_adapter import driver_constraints, optimizer_message

#: One stacked table of bounds per driver (rebuilt when its constraint set changes).
_TABLES = weakref.WeakKeyDictionary()


def constraint_violations(driver):
    """
    Violation of every driver constraint, unscaled and relative to its ``ref``.

    Parameters
    ----------
    driver : om.Driver
        A driver after at least one model evaluation.

    Returns
    -------
    dict
        name -> (worst violation in the constraint's units, worst violation / |ref - ref0|),
        both >= 0 (`scmdao.core.violation.metadata_violation`): 0 when the constraint holds,
        inf when a value is NaN.
    """
    values = driver.get_constraint_values(driver_scaling=False)
    table = _TABLES.get(driver)
    if table is None:
        table = _TABLES[driver] = ViolationTable(driver_constraints(driver))
    table.metadata = driver_constraints(driver)
    absolute, relative = table.violations(values), table.violations(values, relative=True)
    return {name: (absolute[name], relative[name]) for name in absolute}


class ProgressRecorder(CaseRecorder):
    """
    The progress of a driver: one line per recorded iteration, and a status line per stage.

    Each iteration's line (its number, the objective, the worst constraint and the time) goes
    to ``log`` (``DIR/run.log``: written as each iteration is recorded, so that a run stopped
    by a signal, an error or a kill keeps every line) and to ``stream``; the stage that runs (the
    staged drivers' `progress`, or the optimizer's name) is a task of ``display``, with its
    evaluations, failed ones, best feasible objective and the worst violation of its last
    point, and a summary line when it ends.

    Parameters
    ----------
    stream : file-like or None
        Where to print each iteration's line too (default ``sys.stdout``), with ``echo``.
    label : str
        Prefix of each line (for instance the case name).
    log : str, Path or None
        The file of every iteration's line (``run.log``; an MPI rank that records its own
        cases writes ``run.log_<rank>``, as the SqliteRecorder writes ``cases.sql_<rank>``).
    append : bool
        Append to ``log`` (a resumed run) instead of starting it anew.
    display : scmdao.core.progress.Display or None
        The progress display (None: none).
    feasibility_tol : float
        Largest constraint violation (in the constraint's units) of a feasible point.
    echo : bool
        Print each iteration's line to ``stream`` (a ``display`` that is verbose prints them
        as well).

    Attributes
    ----------
    stream : file-like or None
        Where each line is printed, if anywhere.
    label : str
        Line prefix.
    """

    def __init__(
        self,
        stream=None,
        label='',
        log=None,
        append=False,
        display=None,
        feasibility_tol=1e-6,
        echo=True,
    ):
        super().__init__(record_viewer_data=False)
        self.stream = (stream or sys.stdout) if echo else None
        self.label = label
        self._log_path = log
        self._append = append
        self._log = None
        self._display = display
        self._tol = feasibility_tol
        self._t0 = self._last = time.perf_counter()
        self._n = 0
        self._task = None
        self._stage = None

    def startup(self, recording_requester, comm=None):
        """Reset the clock and open the log at the start of a run."""
        super().startup(recording_requester, comm)
        self._t0 = self._last = time.perf_counter()
        self._n = 0
        recording = self.record_on_process is not False  # None: serial
        if self._log_path is not None and self._log is None and recording:
            path = self._log_path
            if self.parallel:  # every recording rank its own file, as its cases
                path = f'{path}_{comm.rank}'
            self._log = LineLog(path, append=self._append)

    def record_iteration_driver(self, recording_requester, data, metadata):
        """Log (and show) one driver iteration."""
        driver = recording_requester
        self._n += 1
        obj = driver.get_objective_values(driver_scaling=False)
        oname, oval = next(iter(obj.items()))
        value = float(np.ravel(oval)[0])
        worst_name, worst, feasible = '-', 0.0, True
        for name, (absolute, rel) in constraint_violations(driver).items():
            feasible = feasible and absolute <= self._tol
            if rel > worst:
                worst_name, worst = name, rel
        ok = metadata.get('success', 1)
        line = (
            f'{self.label}iter {self._n:4d}  {oname} = {value:12.5f}  '
            f'worst constraint {worst:9.2e} ({worst_name})  '
            f'{"" if ok else "FAILED  "}{time.perf_counter() - self._t0:7.1f} s'
        )
        if self._log is not None:
            self._log.write(line)
        if self.stream is not None:
            self.stream.write(line + '\n')
            self.stream.flush()
        if self._display is not None:
            try:
                self._display.line(line)
                scaled = driver.get_objective_values(driver_scaling=True)[oname]
                point = (ok and feasible, float(np.ravel(scaled)[0]), value)
                self._show(driver, oname, point, worst, worst_name, ok)
            except Exception as err:
                # what is shown never stops a run: the log and the recorder go on
                self._display = self._task = None
                warnings.warn(f'the progress display stopped: {err!r}', stacklevel=1)
        self._last = time.perf_counter()

    def _show(self, driver, oname, point, worst, worst_name, ok):
        """Count an iteration in its stage's task (a new task when the stage changes)."""
        stage, budget = _progress(driver)
        if stage != self._stage or self._task is None:
            self.finish_stage(driver)
            self._stage = stage
            self._task = self._display.task(f'{self.label}{stage}')
            self._task.start = self._last  # from the end of the stage before
            self._best = None
            kept = len(driver_constraints(driver))  # fewer in RandomRestart's first stage
            self._relaxed = kept < len(driver.problem.model.get_constraints())
            self._oname = oname
        feasible, scaled, value = point
        if feasible and (self._best is None or scaled < self._best[0]):
            self._best = (scaled, value)
        task = self._task
        if budget is not None and budget[2] == 'samples':
            task.total, task.exact, task.unit, budget = budget[1], budget[3], 'samples', None
        task.update(
            done=task.done + 1,
            failed=task.failed + (0 if ok else 1),
            budget=None if budget is None else budget[:3],
            notes=self._notes(worst, worst_name),
        )

    def _notes(self, worst=None, worst_name=None):
        """The best feasible objective, and the worst violation of the last point."""
        # a stage that leaves constraints out judges its points by the ones it keeps
        kept = ' (of the stage constraints)' if self._relaxed else ''
        if self._best is not None:
            best = f'best feasible {self._oname} {self._best[1]:.6g}{kept}'
        else:
            best = f'no feasible point{kept}{"" if worst is None else " yet"}'
        if worst is None:
            return [best]
        return [best, f'worst violation {worst:.1e} ({worst_name})']

    def finish_stage(self, driver=None, result=None):
        """
        End the running stage's task with its summary line (nothing if no stage runs).

        Parameters
        ----------
        driver : om.Driver or None
            The driver, whose `stage_summary` (or optimizer message) says how the stage ended.
        result : str or None
            What to say instead (``stopped``).
        """
        task, self._task = self._task, None
        if task is None:
            return
        if result is None and driver is not None:
            result = _stage_result(driver, self._stage)
        task.finish(result, notes=self._notes(), end=self._last)  # at its last iteration

    def shutdown(self):
        """Close the log, and end a stage still shown (a run stopped before its end)."""
        self.finish_stage(result='stopped')
        if self._log is not None:
            self._log.close()
            self._log = None

    def record_metadata_system(self, system, run_number=None):
        """Nothing to record."""

    def record_metadata_solver(self, solver, run_number=None):
        """Nothing to record."""

    def record_iteration_system(self, recording_requester, data, metadata):
        """Nothing to record."""

    def record_iteration_solver(self, recording_requester, data, metadata):
        """Nothing to record."""

    def record_iteration_problem(self, recording_requester, data, metadata):
        """Nothing to record."""

    def record_derivatives_driver(self, recording_requester, data, metadata):
        """Nothing to record."""

    def record_viewer_data(self, model_viewer_data):
        """Nothing to record."""


def _progress(driver):
    """The stage a display shows and its budget (`StagedDriver.progress`), or the driver's name."""
    progress = getattr(driver, 'progress', None)
    if progress is None:
        return type(driver).__name__, None
    stage, budget = progress()
    return stage or 'driver', budget


def _stage_result(driver, stage):
    """How a stage ended, in a few words: the optimizer's message, or feasible / infeasible."""
    row = getattr(driver, 'stage_summary', {}).get(stage)
    if row is None:  # a run of one stage: its optimizer's message
        message = optimizer_message(driver)
        return None if message is None else message.rstrip('.')
    if row.get('error'):
        return 'stopped on a failed analysis'
    if row.get('message'):
        return str(row['message']).rstrip('.')
    if 'feasible' in row and not isinstance(row['feasible'], bool):
        return f'{row["feasible"]} feasible'
    if 'feasible' in row:
        return 'feasible' if row['feasible'] else 'not feasible'
    if row.get('max_violation') is not None:
        tol = driver.options['feasibility_tol']
        return 'feasible' if row['max_violation'] <= tol else 'not feasible'
    return None
