"""
A study of a case: a run of its driver, or a sweep of runs over the maneuver time limit.

The entry points, by the module that does each job:

- `run_study` (`scmdao.problem.runner`): the checked, locked run of the driver with its
  recorder, and what it writes into its output directory.
- `run_sweep` (`scmdao.problem.sweep`): one run per T_max of a case's ``[sweep]``, and the
  sweep's table.
- `scmdao.problem.summary`: the summary (``summary.json``), with the re-solves it compares the
  optimum with (`scmdao.problem.summary.performance`, the trim check).
- `scmdao.problem.report`: the report (``report.md``), from the summary alone.
- `scmdao.problem.n2`: the N2 diagram.
- `scmdao.core.rundir`: the directory's lock and the resume of an interrupted run.
"""

from scmdao.problem.runner import run_study
from scmdao.problem.summary import FEASIBILITY_TOL
from scmdao.problem.sweep import run_sweep

__all__ = ['FEASIBILITY_TOL', 'run_study', 'run_sweep']
