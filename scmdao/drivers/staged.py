"""
StagedDriver: what scmdao's staged drivers (RandomRestart, GlobalSearch) have in common.

A staged driver is a `om.ScipyOptimizeDriver` (its optimizer runs the local stages) that runs its
stages one after the other, each with a name that prefixes the names of the cases it records
(``search_rank0:RandomRestart_SLSQP|7``) and a row in `stage_summary`. It works in the
normalized design space (each design variable mapped to [0, 1] by its bounds, which must be
finite), records a failed analysis (``om.AnalysisError``) with ``success=0`` and its message
(`FailureRecording`) and treats it as an infeasible point, and calls two hooks: ``stage_hook``
as each stage starts, ``sample_hook`` after a sample is set and before it is evaluated.

Under MPI with ``run_parallel`` the problem's communicator is split into
``comm.size // procs_per_model`` model copies (OpenMDAO's DOE pattern: every copy records its
own file ``cases.sql_<rank>``); `StagedDriver._spread` evaluates a list of samples round robin
over the copies and gathers the results on every rank, each sample recorded under its own case
number, so that a parallel run records the cases of a serial one. The other stages are single
runs that every copy makes and the first copy records.
"""

import contextlib
import io
import sys

import numpy as np
import openmdao.api as om
from openmdao.utils.mpi import MPI

from scmdao.core.violation import ViolationTable
from scmdao.drivers.openmdao_adapter import FailureRecording, optimizer_message


class StagedDriver(FailureRecording, om.ScipyOptimizeDriver):
    """
    Base of the staged drivers: stages, hooks, normalized design space, model copies.

    Parameters
    ----------
    **kwargs : dict
        Driver options.

    Attributes
    ----------
    stage_summary : dict
        Stage name -> dict with ``evaluations``, ``failures`` and what the stage adds
        (``success``, ``objective``, ``max_violation``, ``x``, ...) after a run.
    """

    #: The stage names, in order (for the description of ``stage_hook``).
    STAGES = ()
    #: The stages whose samples `_spread` spreads over the model copies (every copy records its
    #: own); in the other stages only the first copy records.
    SPREAD_STAGES = ()

    #: The sampling stages' budgets: stage -> (option, exact), ``exact`` True if the stage
    #: evaluates all of them (for a progress display, `progress`).
    SAMPLE_BUDGETS = {}

    #: The driver's name in its case names (``<NAME>_<optimizer>``) and the ``desc`` of its
    #: ``search_variables`` option.
    NAME = 'Staged'
    SEARCH_VARIABLES_DESC = 'design variables sampled (default: all)'

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.stage_summary = {}
        self._stage = None
        self._whole_comm = None
        self._copy_index = 0
        self._n_copies = 1
        self._record_here = True
        self._recorders = []
        self._violation_table = None
        self._optimizing = False

    def declare_options(self):
        """Declare the hooks, the model copies and the feasibility tolerance."""
        stages = ', '.join(repr(s) for s in self.STAGES)
        self.options.declare(
            'stage_hook',
            default=None,
            allow_none=True,
            recordable=False,
            desc=f'callable(problem, stage) run as each stage starts (stage one of {stages}), '
            'e.g. to switch off the analyses that only some constraints need',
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
            desc='under MPI, spread the samples of the sampling stages over the model copies',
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
        self.options.declare(
            'search_variables',
            types=list,
            default=[],
            desc=self.SEARCH_VARIABLES_DESC,
        )

    def driver_name(self):
        """
        The driver part of the recorded case names.

        Returns
        -------
        str
            ``<NAME>_<optimizer>``.
        """
        return f'{self.NAME}_{self.options["optimizer"]}'

    def progress(self):
        """
        What a progress display shows of the run now: the stage and its budget.

        Returns
        -------
        stage : str or None
            The running stage, one of `STAGES` (the parts of a local run count as its stage);
            None between runs.
        budget : tuple or None
            ``(done, total, unit, exact)``: an optimizer stage's iterations against ``maxiter``,
            a sampling stage's samples against its option (`SAMPLE_BUDGETS`; under MPI
            estimated from this model copy's share), ``exact`` True if the stage spends all of
            it; None for a stage without a budget.
        """
        stage = self._stage
        if stage is None:
            return None, None
        shown = next((s for s in self.STAGES if stage == s or stage.startswith(f'{s}_')), stage)
        if self._optimizing:
            return shown, (self.optimizer_iterations, self.options['maxiter'], 'iteration', False)
        if shown in self.SAMPLE_BUDGETS:
            option, exact = self.SAMPLE_BUDGETS[shown]
            total = self.options[option]
            done = self.stage_summary.get(stage, {}).get('evaluations', 0) * self._n_copies
            return shown, (min(done, total), total, 'samples', exact)
        return shown, None

    # --------------------------------------------------------------------------------------
    # MPI: model copies (colors), as OpenMDAO's DOE and Analysis drivers make them

    @property
    def model_copies(self):
        """The number of model copies the sampling stages spread their samples over."""
        return self._n_copies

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
        self._whole_comm = comm
        self._copy_index, self._n_copies = 0, 1
        if not (MPI and self.options['run_parallel']) or comm.size == 1:
            return comm
        ppm = self.options['procs_per_model']
        if comm.size % ppm:
            raise RuntimeError(
                f'{self.msginfo}: {comm.size} MPI processes cannot be split into model copies '
                f'of procs_per_model = {ppm}; use a multiple of {ppm} processes'
            )
        self._n_copies = comm.size // ppm
        self._copy_index = comm.rank % self._n_copies
        for recorder in self._recorders:
            self._record_on_this_process(recorder)
        return comm.Split(self._copy_index)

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
        if MPI and self._n_copies > 1:
            # the first rank of every model copy records (ranks 0 .. copies - 1, one per color)
            recorder.record_on_process = self._whole_comm.rank < self._n_copies

    def record_iteration(self):
        """Record the current case, unless another model copy records this one."""
        if self._record_here:
            super().record_iteration()

    def _copies(self, value):
        """Gather ``value`` from every model copy (a list indexed by color)."""
        if self._n_copies == 1:
            return [value]
        every = self._whole_comm.allgather((self._copy_index, value))
        out = [None] * self._n_copies
        for color, v in every:
            out[color] = v
        return out

    # --------------------------------------------------------------------------------------
    # evaluation and recording

    def on_evaluation(self, failure):
        """
        Count the evaluation in its stage's row.

        Parameters
        ----------
        failure : bool
            True if the analysis failed.
        """
        self._count(failure)

    def _count(self, failure):
        if self._stage is not None:
            row = self.stage_summary.setdefault(self._stage, {'evaluations': 0, 'failures': 0})
            row['evaluations'] += 1
            row['failures'] += int(failure)

    def _evaluate(self, x, prefix=None):
        """Run the model at normalized design x, recorded under ``prefix`` (default: the stage).

        True if it ran.
        """
        if self._stage not in self.SPREAD_STAGES:
            self._record_here = self._copy_index == 0
        self._set_normalized(x)
        with self.case_prefix(prefix or self._stage):
            ok = self.recorded_evaluation()
        self.iter_count += 1
        return ok

    def _spread(self, points, hook, judge, iter0, k0=0):
        """
        Evaluate samples spread over the model copies; the results of all, on every rank.

        Sample ``b`` is evaluated by copy ``b % copies`` and recorded as case ``iter0 + b``.

        Parameters
        ----------
        points : list of ndarray
            Normalized designs.
        hook : callable or None
            The sample hook (run after a sample is set, before it is evaluated).
        judge : callable
            ``judge()`` after a sample ran: what to gather of it (picklable).
        iter0 : int
            The case number of the first sample.
        k0 : int
            The number of the first sample in messages and in the rows.

        Returns
        -------
        rows : list of tuple
            ``(k0 + b, ran, judge() or None, x)`` in sample order, ``x`` as the hook left it.
        last : int or None
            The number of the last sample this copy evaluated.
        """
        mine, last = [], None
        for b, xs in enumerate(points):
            if b % self._n_copies != self._copy_index:
                continue
            # every sample has its own case number, whichever model copy evaluates it
            self.iter_count = iter0 + b
            try:
                xs = self._prepare(xs, hook)
                ran = self._evaluate(xs)
                row = (k0 + b, ran, judge() if ran else None, xs, None)
            except Exception as err:
                if self._n_copies == 1:
                    raise
                # the other copies wait in the gather below: raise everywhere, not here only
                row = (k0 + b, False, None, xs, f'{type(err).__name__}: {err}')
            mine.append(row)
            last = k0 + b
        results = sorted((r for part in self._copies(mine) for r in part), key=lambda r: r[0])
        errors = [(k, e) for k, _, _, _, e in results if e is not None]
        if errors:
            k, e = errors[0]
            raise RuntimeError(f'{self.msginfo}: the {self._stage} stopped on sample {k}: {e}')
        self.iter_count = iter0 + len(points)
        return [r[:4] for r in results], last

    def _prepare(self, xs, hook):
        """Set a sample and run the sample hook; the sample as the hook left it."""
        if hook is None:
            return xs
        self._set_normalized(xs)
        hook(self.problem)
        return self._normalized()

    # --------------------------------------------------------------------------------------
    # design-space helpers

    def _setup_design_space(self):
        """Read the design variables, constraints and bounds at the start of a run."""
        model = self.problem.model
        # the driver's own metadata (bounds unscaled), through the model's public accessors
        self._dvs = model.get_design_vars()
        cons = model.get_constraints()
        self._all_cons = {n: cons[n] for n in self.active_constraint_names()}
        self._lo, self._hi = self._bounds()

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
        """Entries of the flattened design vector that are sampled (``search_variables``)."""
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

    def _local(self, stage, cons, box=None, prefix=None):
        """
        One local optimization with the constraints ``cons`` and optional box [lo, hi].

        Its cases are recorded under ``prefix`` (default: the stage name); True if it ended
        without a failure.
        """
        self._enter(stage)
        self._record_here = self._copy_index == 0
        bounds = None
        if box is not None:
            lo = self._lo + box[0] * (self._hi - self._lo)
            hi = self._lo + box[1] * (self._hi - self._lo)
            bounds, i = {}, 0
            for name, meta in self._dvs.items():
                bounds[name] = (lo[i : i + meta['size']].copy(), hi[i : i + meta['size']].copy())
                i += meta['size']
        every = set(cons) >= set(self._all_cons)
        # a stage that leaves constraints out leaves the design variables that only they
        # depend on (the turn trim's unknowns) without effect by design: the optimizer's check
        # for such variables waits for the stage with every constraint
        with (
            self.case_prefix(prefix or stage),
            self.restricted(constraints=None if every else cons, bounds=bounds),
            self.jacobian_check(enabled=every),
        ):
            self._optimizing = True
            try:
                with _without_failure_banner():
                    failed = super().run()
                error = None
            except om.AnalysisError as err:
                failed, error = True, str(err)
            finally:
                self._optimizing = False
        row = self.stage_summary.setdefault(stage, {'evaluations': 0, 'failures': 0})
        message = None if error is not None else optimizer_message(self)
        row.update({'success': not failed, 'error': error, 'message': message})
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


class _BannerFilter(io.TextIOBase):
    """
    A stdout that passes everything on except ScipyOptimizeDriver's failure banner.

    ScipyOptimizeDriver prints ``Optimization FAILED.``, scipy's message and a rule of 35 dashes
    whenever a run ends unconverged, quiet or not. A staged driver's local run that stops on its
    iteration limit is one stage of many and its outcome is in `stage_summary` (``success``,
    ``message``), so that banner would be a warning the user cannot act on. Text that cannot be
    the start of the banner is passed on as it comes; the rest of the stream's interface
    (``fileno``, ``isatty``, ``encoding``, ...) is the wrapped stream's.
    """

    BANNER = 'Optimization FAILED.'
    RULE = '-' * 35
    #: Lines dropped after the banner, at most, looking for its rule.
    MAX_BANNER_LINES = 6

    def __init__(self, stream):
        super().__init__()
        self._stream, self._line, self._drop = stream, '', 0

    def writable(self):
        """A stdout is writable."""
        return True

    def __getattr__(self, name):
        return getattr(self._stream, name)

    @property
    def encoding(self):
        """The wrapped stream's encoding."""
        return getattr(self._stream, 'encoding', None)

    def fileno(self):
        """The wrapped stream's file descriptor."""
        return self._stream.fileno()

    def isatty(self):
        """Whether the wrapped stream is a terminal."""
        return self._stream.isatty()

    def write(self, text):
        """Pass text on, unless it belongs to the banner."""
        self._line += text
        *lines, self._line = self._line.split('\n')
        for line in lines:
            if self._drop:
                self._drop = 0 if line == self.RULE else self._drop - 1
            elif line == self.BANNER:
                self._drop = self.MAX_BANNER_LINES
            else:
                self._stream.write(line + '\n')
        if self._line and not self._drop and not self.BANNER.startswith(self._line):
            self._stream.write(self._line)  # a partial line that cannot become the banner
            self._line = ''
        return len(text)

    def flush(self):
        """Flush what was passed on."""
        self._stream.flush()

    def close_line(self):
        """Pass on a last line that has no newline."""
        if self._line and not self._drop:
            self._stream.write(self._line)
        self._line = ''


@contextlib.contextmanager
def _without_failure_banner():
    """Run a block with ScipyOptimizeDriver's failure banner left out of stdout."""
    stream = _BannerFilter(sys.stdout)
    with contextlib.redirect_stdout(stream):
        try:
            yield
        finally:
            stream.close_line()
            stream.flush()
