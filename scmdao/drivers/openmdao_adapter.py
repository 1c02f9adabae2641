"""
The one adapter between scmdao's drivers and the parts of OpenMDAO that are not public.

scmdao's drivers use OpenMDAO's public interface wherever it has one: ``Problem.set_val`` and
``get_val``, ``Driver.get_design_var_values``, ``get_constraint_values`` and
``get_objective_values``, ``Driver.add_recorder`` and ``record_iteration``,
``CaseRecorder.record_on_process``, ``System.get_design_vars`` and ``get_constraints`` (whose
metadata are the driver's own, bounds unscaled), and ``Autoscaler.setup`` (which recomputes the
scaled bounds from that metadata). What OpenMDAO 3.45 offers no public way to do is here, and
only here:

- a driver subclass declares its options in ``Driver._declare_options`` and names its cases in
  ``Driver._get_name`` (`DriverAdapter` forwards them to ``declare_options`` and
  ``driver_name``);
- a driver splits the communicator into model copies in ``Driver._setup_comm``
  (``model_comm``);
- every model evaluation goes through ``Driver._run_solve_nonlinear``, and the recorder takes
  ``success`` and ``msg`` from ``Driver._get_recorder_metadata``: `FailureRecording` records a
  failed analysis as failed (ScipyOptimizeDriver leaves ``success=1``) and calls
  ``on_evaluation`` after each evaluation; after a failure it clears the solvers' print stack
  (``System._clear_iprint``), as OpenMDAO's own drivers do;
- the containing problem is ``Driver._problem()`` (``problem``);
- a driver sets a design variable through ``Driver._set_design_var`` (OpenMDAO deprecated the
  public ``set_design_var`` in its favour);
- a recorded evaluation outside the optimizer's loop is ``RecordingDebugging`` (not exported by
  ``openmdao.api``), and the prefix of the case names is the problem's recording stack
  (``Driver._recording_iter.prefix``) (``recorded_evaluation``, ``case_prefix``);
- an optimization over a subset of the constraints, or in a smaller box, changes the driver's
  constraint metadata (``Driver._cons``), its constraint vector (``Driver._vectors``, an
  ``OptimizerVector`` laid out over ``_cons``) and the design-variable bounds in its metadata
  (unscaled since OpenMDAO 3.44), then lets the public ``Autoscaler.setup`` recompute the scaled
  bounds (`DriverAdapter.restricted`); ScipyOptimizeDriver's check of the total jacobian for
  zero rows and columns is its flag ``_check_jac`` (``jacobian_check``), and the message of its
  last run is in scipy's result, ``_scipy_optimize_result`` (``optimizer_message``);
- an ``AnalysisDriver`` runs each sample in ``_run_sample``, keeps the sample's status in
  ``_metadata``, its name in ``_name``, its communicator and model copies in ``_problem_comm``
  and ``_num_colors`` (`SampleHooks`); and a model's vectors are ``System._outputs`` and
  ``_inputs`` (`set_analysis_values_nan`).

`ASSUMED` lists every one of these attributes; tests/drivers/test_openmdao_adapter.py checks that
each exists and behaves as assumed on the installed OpenMDAO, and fails naming the OpenMDAO
version and the attribute when an upgrade breaks one.
"""

import contextlib
import traceback

import numpy as np
import openmdao
import openmdao.api as om
from openmdao.core.driver import Driver, RecordingDebugging
from openmdao.core.system import System
from openmdao.vectors.optimizer_vector import OptimizerVector

#: (owner, attribute, why): every non-public OpenMDAO attribute this module relies on. Owners
#: are classes, or 'driver' / 'analysis driver' / 'system' for attributes set on instances.
ASSUMED = (
    (Driver, '_declare_options', 'a driver subclass declares its options'),
    (Driver, '_get_name', 'the driver part of the recorded case names'),
    (Driver, '_setup_comm', 'a driver splits the communicator into model copies'),
    (Driver, '_run_solve_nonlinear', 'the one model evaluation of a driver'),
    (Driver, '_get_recorder_metadata', 'success and msg of a recorded case'),
    (Driver, '_set_design_var', 'set a design variable (public set_design_var deprecated)'),
    (Driver, '_recording_iter', 'the recording stack, whose prefix starts the case names'),
    (
        om.ScipyOptimizeDriver,
        '_gradfunc',
        'reads _check_jac before the first gradient check; counts the optimizer iterations',
    ),
    (System, '_clear_iprint', 'clear the solvers print stack after a failed evaluation'),
    (om.AnalysisDriver, '_run_sample', 'evaluate and record one sample'),
    ('driver', '_problem', 'weak reference to the containing problem'),
    ('driver', '_cons', 'the constraints the optimizer sees'),
    ('driver', '_designvars', 'the design variables and their unscaled bounds'),
    ('driver', '_vectors', "the driver's optimizer vectors, laid out over _cons"),
    ('driver', '_check_jac', "ScipyOptimizeDriver's flag: check the first total jacobian"),
    ('driver', '_scipy_optimize_result', "ScipyOptimizeDriver's last scipy result (message)"),
    ('analysis driver', '_metadata', 'success and msg of the last sample'),
    ('analysis driver', '_name', 'the driver part of the recorded case names'),
    ('analysis driver', '_problem_comm', 'the communicator of the whole problem'),
    ('analysis driver', '_num_colors', 'the number of model copies'),
    ('system', '_outputs', "a system's output vector"),
    ('system', '_inputs', "a system's input vector"),
)

#: The OpenMDAO version the assumptions were last checked against.
CHECKED_VERSION = '3.45.1'


def driver_constraints(driver):
    """
    The constraints a driver's optimizer sees, name -> metadata (``driver._cons``).

    OpenMDAO 3.45 has no public accessor for the driver's own constraint table (the model's
    ``get_constraints()`` is the model's declaration, not what a stage of a driver left in force).

    Parameters
    ----------
    driver : om.Driver
        A driver after ``final_setup``.

    Returns
    -------
    dict
        Constraint name -> metadata.
    """
    return driver._cons


def optimizer_message(driver):
    """
    The message of a ScipyOptimizeDriver's last run (``Iteration limit reached``, ...), or None.

    OpenMDAO 3.45 prints it and keeps scipy's ``OptimizeResult`` in a private attribute only.

    Parameters
    ----------
    driver : om.ScipyOptimizeDriver
        The driver, after a run.

    Returns
    -------
    str or None
        scipy's message; None before a run. After a run that ended in an exception it is the
        message of the run before (OpenMDAO sets it on a normal return only): the caller knows
        of the exception and does not ask.
    """
    result = getattr(driver, '_scipy_optimize_result', None)
    message = getattr(result, 'message', None)
    return None if message is None else str(message)


def assumption_error(owner, attribute, why):
    """
    The message of a broken assumption: OpenMDAO version, attribute and what it was for.

    Parameters
    ----------
    owner : type or str
        The class, or the kind of object, that should hold the attribute.
    attribute : str
        Its name.
    why : str
        What scmdao uses it for.

    Returns
    -------
    str
        The message.
    """
    where = owner.__name__ if isinstance(owner, type) else owner
    return (
        f'OpenMDAO {openmdao.__version__}: {where}.{attribute} is missing or changed; '
        f'scmdao.drivers.openmdao_adapter relies on it ({why}; checked on OpenMDAO '
        f'{CHECKED_VERSION}): update the adapter'
    )


class DriverAdapter:
    """
    Mixin of an ``om.Driver`` subclass: public names for what OpenMDAO keeps non-public.

    Attributes
    ----------
    problem : om.Problem
        The problem the driver belongs to.
    """

    # ------------------------------------------------------------------------------------------
    # hooks that OpenMDAO calls, forwarded to public-named methods

    def _declare_options(self):
        super()._declare_options()
        self.declare_options()

    def declare_options(self):
        """Declare the driver's own options (before the constructor's keywords are applied)."""

    def _get_name(self):
        return self.driver_name() or super()._get_name()

    def driver_name(self):
        """
        The driver part of the recorded case names.

        Returns
        -------
        str or None
            None for OpenMDAO's name.
        """
        return None

    def _setup_comm(self, comm):
        return self.model_comm(super()._setup_comm(comm))

    def model_comm(self, comm):
        """
        The communicator of this process's model copy (a hook; default: the problem's).

        Parameters
        ----------
        comm : MPI.Comm or FakeComm or None
            The problem's communicator.

        Returns
        -------
        MPI.Comm or FakeComm or None
            The model's.
        """
        return comm

    # ------------------------------------------------------------------------------------------
    # access

    @property
    def problem(self):
        """The problem the driver belongs to."""
        return self._problem()

    def set_design_var_value(self, name, value):
        """
        Set a design variable in the model, in its unscaled (model-side) units.

        Parameters
        ----------
        name : str
            The design variable.
        value : ndarray
            Its value.
        """
        self._set_design_var(name, value)

    def active_constraint_names(self):
        """
        The constraints the optimizer sees now (all, unless a `restricted` block is open).

        Returns
        -------
        list of str
            Their names.
        """
        return list(self._cons)

    def all_constraint_values(self):
        """
        The unscaled values of every constraint, also inside a `restricted` block.

        Returns
        -------
        dict
            Constraint name -> value.
        """
        full = getattr(self, '_unrestricted', None)
        if full is None:
            return self.get_constraint_values(driver_scaling=False)
        active = self._cons, self._vectors['constraint']
        self._cons, self._vectors['constraint'] = full
        try:
            return self.get_constraint_values(driver_scaling=False)
        finally:
            self._cons, self._vectors['constraint'] = active

    @contextlib.contextmanager
    def case_prefix(self, stage):
        """
        Record the cases of a block under ``<prefix>_<stage>`` (``<stage>`` without a prefix).

        Parameters
        ----------
        stage : str
            The stage name.

        Yields
        ------
        None
        """
        rec = self._recording_iter
        base = rec.prefix
        rec.prefix = f'{base}_{stage}' if base else stage
        try:
            yield
        finally:
            rec.prefix = base

    def recorded_evaluation(self):
        """
        Run the model once, recorded as an iteration of this driver.

        Returns
        -------
        bool
            True if it ran, False if the analysis failed (``om.AnalysisError``, recorded as
            failed).
        """
        with RecordingDebugging(self._get_name(), self.iter_count, self):
            try:
                self._run_solve_nonlinear()
            except om.AnalysisError:
                return False
        return True

    @contextlib.contextmanager
    def restricted(self, constraints=None, bounds=None):
        """
        Optimize (in the block) with a subset of the constraints and smaller design bounds.

        Parameters
        ----------
        constraints : list of str or None
            The constraints the optimizer sees (None: all), in the driver's order.
        bounds : dict or None
            Design variable -> (lower, upper) unscaled bounds in the block (None: unchanged).

        Yields
        ------
        None
        """
        saved_cons, saved_vec = self._cons, self._vectors['constraint']
        saved_bounds = {}
        try:
            if constraints is not None:
                self._unrestricted = saved_cons, saved_vec
                keep = set(constraints)
                self._cons = {n: m for n, m in saved_cons.items() if n in keep}
                self._vectors['constraint'] = OptimizerVector.create_from_model(
                    voi_type='constraint', driver=self, driver_scaling=False
                )
            for name, (lo, hi) in (bounds or {}).items():
                meta = self._designvars[name]
                saved_bounds[name] = (meta['lower'], meta['upper'])
                meta['lower'], meta['upper'] = lo, hi
            self._refresh_scaled_bounds()
            yield
        finally:
            self._cons, self._vectors['constraint'] = saved_cons, saved_vec
            self._unrestricted = None
            for name, (lo, hi) in saved_bounds.items():
                self._designvars[name]['lower'], self._designvars[name]['upper'] = lo, hi
            self._refresh_scaled_bounds()

    def _refresh_scaled_bounds(self):
        auto = self.autoscaler
        if auto.setup_requires_run_model:
            raise RuntimeError(
                f'{self.msginfo}: the autoscaler {type(auto).__name__} runs the model in its '
                'setup; a driver that restricts its bounds by stage needs one that does not'
            )
        auto.setup(self)

    @contextlib.contextmanager
    def jacobian_check(self, enabled):
        """
        Switch ScipyOptimizeDriver's check of the first total jacobian on or off in a block.

        The check (``singular_jac_behavior``) warns of design variables that move nothing and of
        constraints that nothing moves; it runs once, at the first gradient after set-up. Off in
        a block, it stays pending for the next one.

        Parameters
        ----------
        enabled : bool
            Whether the check may run in the block.

        Yields
        ------
        None
        """
        pending = self._check_jac
        self._check_jac = pending and enabled
        try:
            yield
        finally:
            # still pending if it was and did not run in the block
            self._check_jac = pending and (not enabled or self._check_jac)


class FailureRecording(DriverAdapter):
    """
    Driver mixin: a model evaluation that raises ``om.AnalysisError`` is recorded as failed.

    OpenMDAO's recorders take ``success`` and ``msg`` from the driver's recorder metadata, which
    ScipyOptimizeDriver leaves at ``success=1``; this mixin sets them from the evaluation, and
    calls `on_evaluation` after every evaluation. It also counts the gradients of each optimizer
    run (`optimizer_iterations`), for a progress display.

    Attributes
    ----------
    evaluation_status : dict
        ``success`` (1 or 0) and ``msg`` (the traceback of a failure) of the last evaluation.
    optimizer_iterations : int
        The gradients computed in the current (or last) run of the ScipyOptimizeDriver
        optimizer: SLSQP computes one per major iteration, the count its ``maxiter`` bounds.
    """

    evaluation_status = {'success': 1, 'msg': ''}
    optimizer_iterations = 0

    def run(self):
        """
        Run the optimizer (ScipyOptimizeDriver's run), counting its iterations from 0.

        Returns
        -------
        bool
            Failure flag.
        """
        self.optimizer_iterations = 0
        return super().run()

    def _gradfunc(self, x_new):
        self.optimizer_iterations += 1
        return super()._gradfunc(x_new)

    def progress(self):
        """
        What a progress display shows of the run now: its stage and that stage's budget.

        Returns
        -------
        stage : str
            The optimizer's name (a run of one stage).
        budget : tuple
            ``(done, total, unit, exact)``: the optimizer's iterations against ``maxiter``
            (``exact`` False: it may converge before).
        """
        return self.options['optimizer'], (
            self.optimizer_iterations,
            self.options['maxiter'],
            'iteration',
            False,
        )

    def _run_solve_nonlinear(self):
        try:
            out = super()._run_solve_nonlinear()
        except om.AnalysisError:
            self.evaluation_status = {'success': 0, 'msg': traceback.format_exc()}
            self._problem().model._clear_iprint()
            self.on_evaluation(failure=True)
            raise
        self.evaluation_status = {'success': 1, 'msg': ''}
        self.on_evaluation(failure=False)
        return out

    def on_evaluation(self, failure):
        """
        Called after every model evaluation (a hook).

        Parameters
        ----------
        failure : bool
            True if the analysis raised ``om.AnalysisError``.
        """

    def _get_recorder_metadata(self, case_name):
        meta = dict(self.evaluation_status)
        meta['name'] = case_name
        return meta


class SampleHooks:
    """
    Mixin of an ``om.AnalysisDriver`` subclass: hooks around each sample and public names.

    Attributes
    ----------
    problem_comm : MPI.Comm or None
        The communicator of the whole problem.
    model_copies : int
        The number of model copies the samples are spread over.
    """

    #: The driver part of the recorded case names (None: OpenMDAO's).
    case_name = None

    def _get_name(self):
        return self.case_name or super()._get_name()

    @property
    def problem(self):
        """The problem the driver belongs to."""
        return self._problem()

    @property
    def problem_comm(self):
        """The communicator of the whole problem."""
        return self._problem_comm

    @property
    def model_copies(self):
        """The number of model copies the samples are spread over."""
        return self._num_colors

    def _run_sample(self, sample, sample_num):
        sample_num = self.before_sample(sample_num)
        super()._run_sample(sample, sample_num)
        self.after_sample(failed=self._metadata['success'] == 0)

    def before_sample(self, sample_num):
        """
        Called before a sample is set and evaluated (a hook).

        Parameters
        ----------
        sample_num : int
            Its number in the sample list.

        Returns
        -------
        int
            The number to record it under (default: the same).
        """
        return sample_num

    def after_sample(self, failed):
        """
        Called after a sample is evaluated and recorded (a hook).

        Parameters
        ----------
        failed : bool
            True if its analysis failed.
        """


def set_analysis_values_nan(model):
    """
    Set every input of a model, and every output but those of its IndepVarComps, to NaN.

    Parameters
    ----------
    model : om.Group
        The (set-up) model.
    """
    for comp in model.system_iter(recurse=True, typ=om.ExplicitComponent):
        if not isinstance(comp, om.IndepVarComp):
            comp._outputs.set_val(np.nan)
    model._inputs.set_val(np.nan)
