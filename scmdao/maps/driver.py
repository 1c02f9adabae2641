"""
MapDriver: an ``om.AnalysisDriver`` that evaluates the points of a design-space map.

AnalysisDriver (unlike DOEDriver, whose recorder metadata marks every case successful) records a
point whose analysis raised ``om.AnalysisError`` with ``success = 0`` and the traceback as its
message, and goes on with the next point. Under MPI, ``run_parallel=True`` spreads the points
over ``comm.size // procs_per_model`` model copies and every copy records its own file
(``cases.sql_<rank>``, plus ``cases.sql_meta``). This subclass adds three things:

- before each point, the outputs of every analysis component and every input are set to NaN,
  so that a component downstream of a failed one records NaN, never a value of an earlier point;
- a progress callback on rank 0;
- ``sample_numbers``: the grid numbers of the samples, so that a resumed map records the points
  it evaluates under the numbers of an uninterrupted one.
"""

import time

import openmdao.api as om

from scmdao.drivers.openmdao_adapter import SampleHooks, set_analysis_values_nan


class MapDriver(SampleHooks, om.AnalysisDriver):
    """
    Evaluate a list of samples, recording every one; failed points are recorded as failed.

    Parameters
    ----------
    samples : list of dict
        The samples, ``{promoted input name: {'val': value}}`` (see ``om.AnalysisDriver``).
    sample_numbers : sequence of int or None
        The grid number of each sample (its case is named ``MapDriver|<number>``); default
        0, 1, ... A resumed map evaluates only the points missing from its recorder, under
        their own numbers.
    progress : callable or None
        Called on rank 0 after each of its points as ``progress(done, failed, total, elapsed)``,
        with ``done`` and ``failed`` estimated over all ranks from rank 0's share.
    **kwargs
        Driver options (``run_parallel``, ``procs_per_model``, ``batch_size``).
    """

    case_name = 'MapDriver'

    def __init__(self, samples=None, progress=None, sample_numbers=None, **kwargs):
        # one batch of all points: AnalysisDriver (3.45) numbers the first sample of every later
        # batch like the last one of the batch before, and a map puts each case at its grid
        # point by that number
        if samples:
            kwargs.setdefault('batch_size', len(samples))
        super().__init__(samples=samples, **kwargs)
        self._progress = progress
        self._n_samples = len(samples) if samples is not None else 0
        if sample_numbers is not None and len(sample_numbers) != self._n_samples:
            raise ValueError(f'{len(sample_numbers)} sample numbers for {self._n_samples} samples')
        self._sample_numbers = None if sample_numbers is None else list(sample_numbers)
        self._local_done = 0
        self._local_failed = 0
        self._start = None

    def run(self):
        """
        Evaluate every sample (in parallel when ``run_parallel`` and under MPI).

        Returns
        -------
        bool
            Failure flag: always False (failed points are recorded, not raised).
        """
        self._local_done = self._local_failed = 0
        self._start = time.perf_counter()
        return super().run()

    def before_sample(self, sample_num):
        """
        Clear the model's values of the previous point; the sample's grid number.

        Parameters
        ----------
        sample_num : int
            Its number in the sample list.

        Returns
        -------
        int
            Its grid number, under which it is recorded.
        """
        # nothing of the previous point may be recorded with this one: every analysis output,
        # and every input (each is transferred again from its source before its component runs;
        # those downstream of a failed component keep NaN)
        set_analysis_values_nan(self.problem.model)
        if self._sample_numbers is not None:
            sample_num = self._sample_numbers[sample_num]
        return sample_num

    def after_sample(self, failed):
        """
        Count the point and report the progress on rank 0.

        Parameters
        ----------
        failed : bool
            True if its analysis failed.
        """
        self._local_done += 1
        self._local_failed += int(failed)
        comm = self.problem_comm
        if self._progress is not None and (comm is None or comm.rank == 0):
            share = self.model_copies if self.options['run_parallel'] else 1
            self._progress(
                min(self._local_done * share, self._n_samples),
                self._local_failed * share,
                self._n_samples,
                time.perf_counter() - self._start,
            )
