"""A case recorder that prints one line per driver iteration: objective, worst constraint, time."""

import sys
import time

import numpy as np
from openmdao.recorders.case_recorder import CaseRecorder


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
        name -> (absolute violation in the constraint's units, violation / |ref|), both >= 0,
        the maximum over the constraint's entries.
    """
    values = driver.get_constraint_values(driver_scaling=False)
    out = {}
    for name, meta in driver._cons.items():
        v = np.atleast_1d(values[name]).astype(float)
        viol = np.zeros_like(v)
        if meta['equals'] is not None:
            viol = np.abs(v - meta['equals'])
        else:
            if meta['lower'] is not None:
                viol = np.maximum(viol, np.atleast_1d(meta['lower']) - v)
            if meta['upper'] is not None:
                viol = np.maximum(viol, v - np.atleast_1d(meta['upper']))
        ref = meta['ref'] if meta['ref'] is not None else 1.0
        rel = viol / np.abs(np.atleast_1d(ref))
        out[name] = (
            float(np.max(viol)) if viol.size else 0.0,
            float(np.max(rel)) if rel.size else 0.0,
        )
    return out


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
