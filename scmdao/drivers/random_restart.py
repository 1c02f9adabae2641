"""
RandomRestartDriver: the reference's "simple strategy" for a disconnected feasible set (SPEC 9).

1. ``unconstrained``: optimize without the operational constraints, from the start design;
2. ``check``: evaluate every constraint there; if all hold, that is the answer;
3. ``search``: sample designs uniformly (seeded) in a ball of radius r around that optimum, in the
   normalized design space (each design variable mapped to [0, 1] by its bounds), until one
   satisfies every constraint or ``max_samples`` are spent;
4. ``restricted``: optimize with every constraint from the feasible sample, with the design
   variables restricted to the ball of the same radius around it (the max-norm ball, i.e. a box,
   intersected with the bounds).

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
from openmdao.utils.mpi import MPI

from scmdao.core.violation import ViolationTable
from scmdao.drivers.openmdao_adapter import FailureRecording
from scmdao.drivers.restart_options import CASE_OPTIONS, DESCRIPTIONS, check_positive


class RecordingScipyOptimizeDriver(FailureRecording, om.ScipyOptimizeDriver):
    """ScipyOptimizeDriver whose recorder marks failed analyses with ``success=0``."""


class RandomRestartDriver(FailureRecording, om.ScipyOptimizeDriver):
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

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.stage_summary = {}
        self.radius_used = None
        self._stage = None
        self._switches = None
        self._best_first = None
        self._last_good = None
        self._problem_comm = None
        self._color = 0
        self._num_colors = 1
        self._record_here = True
        self._recorders = []
        self._violation_table = None

    def declare_options(self):
        """Declare the options of the stages, the search and the model copies."""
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
        self.options.declare(
            'search_variables',
            types=list,
            default=[],
            desc='design variables sampled in the search and restricted to the ball in the '
            'last stage (default: all); the others keep their values or are set by sample_hook',
        )
        self.options.declare(
            'stage_hook',
            default=None,
            allow_none=True,
            recordable=False,
            desc='callable(problem, stage) run as each stage starts (stage one of '
            "'unconstrained', 'check', 'search', 'restricted', 'final'), e.g. to switch off "
            'the analyses that only the operational constraints need during the first stage',
        )
        self.options.declare(
            'sample_hook',
            default=None,
            allow_none=True,
            recordable=False,
            desc='callable(problem) run after a sample is set and before it is evaluated, '
            'e.g. to re-solve state variables (trims) for the sampled design',
        )
        self.options.declare(
            'run_parallel',
            types=bool,
            default=False,
            desc='under MPI, spread the samples of each search batch over the model copies',
        )
        self.options.declare(
            'procs_per_model',
            types=int,
            default=1,
            lower=1,
            desc='MPI ranks per model copy when run_parallel',
        )
        self.options.declare(
            'feasibility_tol',
            types=float,
            default=1e-6,
            lower=0.0,
            desc='largest constraint violation (unscaled) of a feasible point',
        )

    def driver_name(self):
        """
        The driver part of the recorded case names.

        Returns
        -------
        str
            ``RandomRestart_<optimizer>``.
        """
        return f'RandomRestart_{self.options["optimizer"]}'

    # --------------------------------------------------------------------------------------
    # MPI: model copies (colors), as OpenMDAO's DOE and Analysis drivers make them

    @property
    def model_copies(self):
        """The number of model copies the search spreads its samples over."""
        return self._num_colors

    def model_comm(self, comm):
        """
        Split the problem's communicator into model copies when ``run_parallel``.

        Parameters
        ----------
        comm : MPI.Comm or FakeComm or None
            The problem's communicator.

        Returns
        -------
        MPI.Comm or FakeComm or None
            This process's model copy's.
        """
        self._problem_comm = comm
        self._color, self._num_colors = 0, 1
        if not (MPI and self.options['run_parallel']) or comm.size == 1:
            return comm
        ppm = self.options['procs_per_model']
        if comm.size % ppm:
            raise RuntimeError(
                f'{self.msginfo}: {comm.size} MPI processes cannot be split into model copies '
                f'of procs_per_model = {ppm}; use a multiple of {ppm} processes'
            )
        self._num_colors = comm.size // ppm
        self._color = comm.rank % self._num_colors
        for recorder in self._recorders:
            self._record_on_this_process(recorder)
        return comm.Split(self._color)

    def add_recorder(self, recorder):
        """
        Add a recorder to the driver (under MPI, the first rank of each model copy records).

        Parameters
        ----------
        recorder : om.CaseRecorder
            The recorder.
        """
        super().add_recorder(recorder)
        self._recorders.append(recorder)
        self._record_on_this_process(recorder)

    def _record_on_this_process(self, recorder):
        if MPI and self._num_colors > 1:
            # the first rank of every model copy records (ranks 0 .. copies - 1, one per color)
            recorder.record_on_process = self._problem_comm.rank < self._num_colors

    def record_iteration(self):
        """Record the current case, unless another model copy records this one."""
        if self._record_here:
            super().record_iteration()

    def _copies(self, value):
        """Gather ``value`` from every model copy (a list indexed by color)."""
        if self._num_colors == 1:
            return [value]
        every = self._problem_comm.allgather((self._color, value))
        out = [None] * self._num_colors
        for color, v in every:
            out[color] = v
        return out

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
        if failure or self._stage != 'unconstrained':
            return
        tol = self.options['feasibility_tol']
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

    def _count(self, failure):
        if self._stage is not None:
            row = self.stage_summary.setdefault(self._stage, {'evaluations': 0, 'failures': 0})
            row['evaluations'] += 1
            row['failures'] += int(failure)

    def _evaluate(self, x):
        """Run the model at normalized design x, recorded under the stage; True if it ran."""
        if self._stage != 'search':
            self._record_here = self._color == 0
        self._set_normalized(x)
        with self.case_prefix(self._stage):
            ok = self.recorded_evaluation()
        self.iter_count += 1
        return ok

    # --------------------------------------------------------------------------------------
    # design-space helpers

    def _bounds(self):
        lo, hi = [], []
        for name, meta in self._dvs.items():
            size = meta['size']
            lo.append(np.broadcast_to(np.asarray(meta['lower'], float), (size,)))
            hi.append(np.broadcast_to(np.asarray(meta['upper'], float), (size,)))
        lo, hi = np.concatenate(lo), np.concatenate(hi)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise RuntimeError(f'{self.msginfo}: every design variable needs finite bounds')
        return lo, hi

    def _normalized(self):
        vals = self.get_design_var_values(driver_scaling=False)
        x = np.concatenate([np.atleast_1d(vals[n]).ravel() for n in self._dvs])
        return (x - self._lo) / (self._hi - self._lo)

    def _set_normalized(self, xn):
        x = self._lo + np.clip(xn, 0.0, 1.0) * (self._hi - self._lo)
        i = 0
        for name, meta in self._dvs.items():
            self.set_design_var_value(name, x[i : i + meta['size']])
            i += meta['size']

    def _search_mask(self):
        """Entries of the flattened design vector that the search samples."""
        names = self.options['search_variables']
        unknown = [n for n in names if n not in self._dvs]
        if unknown:
            raise RuntimeError(
                f'{self.msginfo}: search_variables {unknown} are not design '
                f'variables; design variables: {list(self._dvs)}'
            )
        mask = []
        for name, meta in self._dvs.items():
            mask += [not names or name in names] * meta['size']
        return np.array(mask, dtype=bool)

    def _operational(self):
        return [n for n in self.options['operational_constraints'] if n in self._all_cons]

    def _violation(self, names=None):
        # every constraint, not only the stage's; a NaN value counts as violated (inf)
        values = self.all_constraint_values()
        if self._violation_table is None:
            self._violation_table = ViolationTable(self._all_cons)
        table = self._violation_table
        table.metadata = self._all_cons
        return table.worst(values, names)[0]

    def _objective(self):
        values = self.get_objective_values(driver_scaling=True)
        return float(np.ravel(next(iter(values.values())))[0])

    # --------------------------------------------------------------------------------------
    # stages

    def _enter(self, stage):
        """Start a stage: set it and run the stage hook."""
        self._stage = stage
        hook = self.options['stage_hook']
        if hook is not None and stage is not None:
            hook(self.problem, stage)

    def _local(self, stage, cons, box=None):
        """One local optimization with the constraints ``cons`` and optional box [lo, hi]."""
        self._enter(stage)
        self._record_here = self._color == 0
        bounds = None
        if box is not None:
            lo = self._lo + box[0] * (self._hi - self._lo)
            hi = self._lo + box[1] * (self._hi - self._lo)
            bounds, i = {}, 0
            for name, meta in self._dvs.items():
                bounds[name] = (lo[i : i + meta['size']].copy(), hi[i : i + meta['size']].copy())
                i += meta['size']
        every = set(cons) >= set(self._all_cons)
        # the stage that leaves constraints out leaves the design variables that only they
        # depend on (the turn trim's unknowns) without effect by design: the optimizer's check
        # for such variables waits for the stage with every constraint
        with (
            self.case_prefix(stage),
            self.restricted(constraints=None if every else cons, bounds=bounds),
            self.jacobian_check(enabled=every),
        ):
            try:
                failed = super().run()
                error = None
            except om.AnalysisError as err:
                failed, error = True, str(err)
        row = self.stage_summary.setdefault(stage, {'evaluations': 0, 'failures': 0})
        row.update({'success': not failed, 'error': error})
        return not failed

    def _note(self, stage, x):
        row = self.stage_summary.setdefault(stage, {'evaluations': 0, 'failures': 0})
        row.update(
            {
                'objective': self._objective(),
                'max_violation': self._violation(),
                'x': [float(v) for v in x],
            }
        )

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
        model = self.problem.model
        # the driver's own metadata (bounds unscaled), through the model's public accessors
        self._dvs = model.get_design_vars()
        cons = model.get_constraints()
        self._all_cons = {n: cons[n] for n in self.active_constraint_names()}
        self._lo, self._hi = self._bounds()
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
            self._stage = None
            self._set_normalized(x1)
            return True
        return self._restricted(xf, r, tol)

    def _search(self, x1, r, tol):
        """Stage 3: the first feasible sample of the ball around x1, batch by batch."""
        self._enter('search')
        rng = np.random.default_rng(self.options['seed'])
        mask = self._search_mask()
        hook = self.options['sample_hook']
        batch_size = max(self.options['search_batch'], self._num_colors)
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
            mine, last = [], None
            for b, xs in enumerate(batch):
                if b % self._num_colors != self._color:
                    continue
                # every sample has its own case number, whichever model copy evaluates it
                self.iter_count = base + done + b
                try:
                    xs = self._prepare(xs, hook)
                    ran = self._evaluate(xs)
                    row = (done + b, ran, ran and self._violation() <= tol, xs, None)
                except Exception as err:
                    if self._num_colors == 1:
                        raise
                    # the other copies wait in the gather below: raise everywhere, not here only
                    row = (done + b, False, False, xs, f'{type(err).__name__}: {err}')
                mine.append(row)
                last = done + b
            results = sorted((r for part in self._copies(mine) for r in part), key=lambda r: r[0])
            errors = [(k, e) for k, _, _, _, e in results if e is not None]
            if errors:
                k, e = errors[0]
                raise RuntimeError(f'{self.msginfo}: the search stopped on sample {k}: {e}')
            failures += sum(1 for _, ran, _, _, _ in results if not ran)
            feasible = [(k, xs) for k, _, ok, xs, _ in results if ok]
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

    def _prepare(self, xs, hook):
        """Set a sample and run the sample hook; the sample as the hook left it."""
        if hook is None:
            return xs
        self._set_normalized(xs)
        hook(self.problem)
        return self._normalized()

    def _restricted(self, xf, r, tol, mask=None):
        """Stage 4: optimize with every constraint in the ball of radius r around xf."""
        if mask is None:
            mask = self._search_mask()
        box = (
            np.where(mask, np.clip(xf - r, 0.0, 1.0), 0.0),
            np.where(mask, np.clip(xf + r, 0.0, 1.0), 1.0),
        )
        self._set_normalized(xf)
        done = self._local('restricted', list(self._all_cons), box=box)
        x2 = self._normalized()
        self._enter('final')
        good = self._evaluate(x2) and self._violation() <= tol
        if not good:
            # the restricted stage failed or ended infeasible: fall back to the feasible sample
            self._evaluate(xf)
            x2 = xf
        self._note('restricted', x2)
        self._stage = None
        return not (done or good) and self._violation() > tol
