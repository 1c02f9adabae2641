"""A case recorder that prints one line per driver iteration: objective, worst constraint, time."""

import sys
import time
import weakref

import numpy as np
from openmdao.recorders.case_recorder import CaseRecorder

from scmdao.core.violation import ViolationTable
from scmdao.drivers.openmdao_adapter import driver_constraints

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
    Print the progress of a driver, one line per recorded iteration.

    Parameters
    ----------
    stream : file-like
        Where to write (default ``sys.stdout``).
    label : str
        Prefix of each line (for instance the study stage).

    Attributes
    ----------
    stream : file-like
        Output stream.
    label : str
        Line prefix.
    """

    def __init__(self, stream=None, label=''):
        super().__init__(record_viewer_data=False)
        self.stream = stream or sys.stdout
        self.label = label
        self._t0 = time.perf_counter()
        self._n = 0

    def startup(self, recording_requester, comm=None):
        """Reset the clock at the start of a run."""
        super().startup(recording_requester, comm)
        self._t0 = time.perf_counter()
        self._n = 0

    def record_iteration_driver(self, recording_requester, data, metadata):
        """Print one line for a driver iteration."""
        driver = recording_requester
        self._n += 1
        obj = driver.get_objective_values(driver_scaling=False)
        oname, oval = next(iter(obj.items()))
        worst_name, worst = '-', 0.0
        for name, (_, rel) in constraint_violations(driver).items():
            if rel > worst:
                worst_name, worst = name, rel
        ok = metadata.get('success', 1)
        self.stream.write(
            f'{self.label}iter {self._n:4d}  {oname} = {float(np.ravel(oval)[0]):12.5f}  '
            f'worst constraint {worst:9.2e} ({worst_name})  '
            f'{"" if ok else "FAILED  "}{time.perf_counter() - self._t0:7.1f} s\n'
        )
        self.stream.flush()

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
