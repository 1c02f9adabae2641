"""
RandomRestartDriver: the reference's "simple strategy" for a disconnected feasible set (SPEC 9).

1. ``unconstrained``: optimize without the operational constraints, from the start design;
2. ``check``: evaluate every constraint there; if all hold, that is the answer;
3. ``search``: sample designs uniformly (seeded) in a ball of radius r around that optimum, in the
   normalized design space (each design variable mapped to [0, 1] by its bounds), until one
   satisfies every constraint or ``max_samples`` are spent;
4. ``restricted``: optimize with every constraint from the feasible sample, with the design
   variables restricted to the ball of the same radius around it (the max-norm ball, i.e. a box,
   intersected with the bounds). If it stops on a failed analysis or ends infeasible, the
   driver ends at the best point of the stage that met every constraint (the sample, if none
   was better).

The search evaluates its samples in batches of ``search_batch`` and stops at the end of the first
batch that holds a feasible sample, taking the first feasible one in sample order. Under MPI with
``run_parallel`` the samples of a batch are spread over the ``comm.size // procs_per_model``
model copies (OpenMDAO's DOE pattern: the communicator is split by color, every color records
its own file ``cases.sql_<rank>``), and the results are gathered on every rank, so that a run on
K ranks evaluates and records the same samples, and ends at the same design, as a serial run
with the same ``search_batch``. The local optimizations (stages 1 and 4) are single runs: every
model copy makes the same run and the first one records it.

The local optimizer is scipy's, through `om.ScipyOptimizeDriver` (SLSQP by default). A failed
analysis (``om.AnalysisError``) is recorded with ``success=0`` and its message, and counts as an
infeasible point; it ends a local optimization stage (SLSQP cannot back off), after which the
driver goes on with the best point it has. Every case is recorded with the stage as its name
prefix, and `stage_summary` holds a per-stage table. The driver works on any OpenMDAO problem
with bounded design variables; the operational constraints are named by option.
"""

import numpy as np
import openmdao.api as om

from scmdao.drivers.openmdao_adapter import FailureRecording
from scmdao.drivers.restart_options import CASE_OPTIONS, DESCRIPTIONS, check_positive
from scmdao.drivers.staged import StagedDriver


class RecordingScipyOptimizeDriver(FailureRecording, om.ScipyOptimizeDriver):
    """ScipyOptimizeDriver whose recorder marks failed analyses with ``success=0``."""


class RandomRestartDriver(StagedDriver):
    """
    Optimum without the operational constraints, random feasible search, restricted optimum.

    Parameters
    ----------
    **kwargs : dict
        Driver options.

    Attributes
    ----------
    stage_summary : dict
        Stage name -> dict with ``evaluations``, ``failures``, ``success``, ``objective``,
        ``max_violation``, ``x`` (normalized design) after a run.
    radius_used : float or None
        The ball radius of the last run (normalized units).
    """

    STAGES = ('unconstrained', 'check', 'search', 'restricted', 'final')
    SPREAD_STAGES = ('search',)
    SAMPLE_BUDGETS = {'search': ('max_samples', False)}
    NAME = 'RandomRestart'
    SEARCH_VARIABLES_DESC = (
        'design variables sampled in the search and restricted to the ball in the last stage '
        '(default: all); the others keep their values or are set by sample_hook'
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.radius_used = None
        self._switches = None
        self._best_first = None
        self._last_good = None
        self._best_restricted = None

    def declare_options(self):
        """Declare the options of the stages, the search and the model copies."""
        super().declare_options()
        for name, (kind, default, _) in CASE_OPTIONS.items():
            types = {'positive': float, 'bool': bool}.get(kind, int)
            self.options.declare(
                name,
                types=types,
                default=default,
                lower=1 if kind == 'count' else None,
                check_valid=check_positive if kind == 'positive' else None,
                desc=DESCRIPTIONS[name],
            )
        self.options.declare(
            'operational_constraints',
            types=list,
            default=[],
            desc='names of the constraints left out of the first stage',
        )

    # --------------------------------------------------------------------------------------
    # evaluation and recording

    def on_evaluation(self, failure):
        """
        Count the evaluation; in the first stage, follow the path (best point, switches).

        Parameters
        ----------
        failure : bool
            True if the analysis failed.
        """
        self._count(failure)
        if failure or self._stage not in ('unconstrained', 'restricted'):
            return
        tol = self.options['feasibility_tol']
        if self._stage == 'restricted':
            # the best point of the restricted stage that meets every constraint: where the
            # driver ends if that stage stops on a failed analysis or ends infeasible
            if self._violation() <= tol:
                f = self._objective()
                if self._best_restricted is None or f < self._best_restricted[0]:
                    self._best_restricted = (f, self._normalized())
            return
        if self._switches is not None:
            self._switches.append(self._violation(self._operational()) <= tol)
        # the best point of the first stage that meets the non-operational constraints: where
        # the search starts if that stage ends on a failed analysis
        others = [n for n in self._all_cons if n not in set(self._operational())]
        if self._violation(others) <= tol:
            f = self._objective()
            if self._best_first is None or f < self._best_first[0]:
                self._best_first = (f, self._normalized())
        self._last_good = self._normalized()

    def _operational(self):
        return [n for n in self.options['operational_constraints'] if n in self._all_cons]

    def _radius(self, path_length):
        r = self.options['radius']
        if self.options['radius_from_switches'] and self._switches:
            flips = int(np.sum(np.diff(np.asarray(self._switches, int)) != 0))
            # the mean distance between switches along the path: a feasible island is at most
            # about that wide, so a ball of that radius reaches the next one
            r = max(1e-3, path_length / (flips + 1)) if path_length > 0 else r
        return float(r)

    def run(self):
        """
        Run the four stages.

        Returns
        -------
        bool
            Failure flag: True if no feasible design was found.
        """
        self.stage_summary = {}
        self._setup_design_space()
        self._switches = [] if self.options['radius_from_switches'] else None
        tol = self.options['feasibility_tol']
        operational = set(self._operational())
        others = [n for n in self._all_cons if n not in operational]
        x0 = self._normalized()

        self._best_first, self._last_good = None, None
        first_ok = self._local('unconstrained', others)
        stopped = not first_ok and bool(self.stage_summary['unconstrained'].get('error'))
        if stopped:
            # SLSQP stopped on a failed analysis: go on from the best point it had reached
            best = self._best_first[1] if self._best_first else self._last_good
            if best is not None:
                self._set_normalized(best)
        x1 = self._normalized()
        path_length = float(np.linalg.norm(x1 - x0))
        self._enter('check')
        # judge the candidate as the search judges a sample: its state variables (the trims)
        # re-solved for its design by the sample hook
        x1 = self._prepare(x1, self.options['sample_hook'])
        ok = self._evaluate(x1)
        self._note('check', x1)
        r = self.radius_used = self._radius(path_length)
        if ok and self._violation() <= tol:
            self.stage_summary['check']['feasible'] = True
            if not stopped:
                self._stage = None
                return False
            # the first stage did not reach its optimum, so a feasible point here is only a
            # start: optimize with every constraint from it (the search is not needed)
            return self._restricted(x1, r, tol)

        xf = self._search(x1, r, tol)
        if xf is None:
            self.stage_summary['search'].update({'feasible': False})
            # the model's values are the last sample's: evaluate the reported design again, so
            # that what the run reports (infeasible) belongs to the design it reports
            self._enter('final')
            self._evaluate(x1)
            self._stage = None
            return True
        return self._restricted(xf, r, tol)

    def _search(self, x1, r, tol):
        """Stage 3: the first feasible sample of the ball around x1, batch by batch."""
        self._enter('search')
        rng = np.random.default_rng(self.options['seed'])
        mask = self._search_mask()
        hook = self.options['sample_hook']
        batch_size = max(self.options['search_batch'], self._n_copies)
        n_max = self.options['max_samples']
        base = self.iter_count
        done, failures, xf, kf, last = 0, 0, None, None, None
        self._record_here = True
        while done < n_max and xf is None:
            batch = []
            for _ in range(min(batch_size, n_max - done)):
                d = np.zeros(x1.size)
                step = rng.normal(size=int(mask.sum()))
                d[mask] = step * r * rng.random() ** (1.0 / mask.sum()) / np.linalg.norm(step)
                batch.append(np.clip(x1 + d, 0.0, 1.0))
            results, last = self._spread(
                batch, hook, lambda: self._violation() <= tol, base + done, k0=done
            )
            failures += sum(1 for _, ran, _, _ in results if not ran)
            feasible = [(k, xs) for k, _, ok, xs in results if ok]
            done += len(batch)
            if feasible:
                kf, xf = feasible[0]
        self.iter_count = base + done
        if xf is not None and last != kf:
            # every model copy continues from the same state, the chosen sample's: a copy whose
            # last evaluation was another sample evaluates it again (not recorded: it is a case
            # of the search already)
            self._record_here = False
            if not (self._evaluate(self._prepare(xf, hook)) and self._violation() <= tol):
                raise RuntimeError(
                    f'{self.msginfo}: sample {kf} was feasible, and is not when evaluated again: '
                    'its analysis depends on what was evaluated before it'
                )
            self.iter_count -= 1
            self._record_here = True
        # the totals over every model copy (each counted only its own evaluations)
        row = self.stage_summary.setdefault('search', {})
        row.update({'evaluations': done, 'failures': failures, 'batch': batch_size})
        if xf is not None:
            self._note('search', xf)
        return xf

    def _restricted(self, xf, r, tol, mask=None):
        """Stage 4: optimize with every constraint in the ball of radius r around xf."""
        if mask is None:
            mask = self._search_mask()
        box = (
            np.where(mask, np.clip(xf - r, 0.0, 1.0), 0.0),
            np.where(mask, np.clip(xf + r, 0.0, 1.0), 1.0),
        )
        self._set_normalized(xf)
        self._best_restricted = None
        done = self._local('restricted', list(self._all_cons), box=box)
        x2 = self._normalized()
        self._enter('final')
        good = self._evaluate(x2) and self._violation() <= tol
        if not good:
            # the restricted stage failed or ended infeasible: fall back to the best feasible
            # point it evaluated (its first is the feasible sample itself), else to the sample
            best = self._best_restricted
            x2 = xf if best is None else best[1]
            self._evaluate(x2)
        self._note('restricted', x2)
        self._stage = None
        return not (done or good) and self._violation() > tol
