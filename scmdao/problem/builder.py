"""
The assembled OpenMDAO problem of a case (SPEC section 8).

The model is `scmdao.problem.model.build_model`'s (geometry -> cavity -> trims -> range [->
maneuver]) under an IVC of the design. The trim unknowns live in each trim group
(``level_trim.thrust``, ``turn_trim.attitude``, ...) and are driver design variables, with the
trim residuals as equality constraints, as in the reference. Every name, scale and bound comes
from `scmdao.config.registry`.
"""

import numpy as np
import openmdao.api as om

from scmdao.config import registry
from scmdao.config.limits import DEFAULT_LIMITS
from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.config.variables import add_registered_output
from scmdao.core.parallel import setup_problem, world_comm
from scmdao.core.recording import add_recorders, problem_options
from scmdao.drivers.global_search import GlobalSearchDriver
from scmdao.drivers.random_restart import RandomRestartDriver, RecordingScipyOptimizeDriver
from scmdao.drivers.restart_options import GLOBAL_OPTIONS
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.problem.case import CaseError, check_case
from scmdao.problem.model import TrimGroup, build_model
from scmdao.trim.residuals import CONTROL_SLICE, TRIM_SLICES, initial_guess, turn_rate
from scmdao.trim.solve import feasible_or_unconstrained_trim

__all__ = ['TrimGroup', 'build_problem', 'operational_constraints']


def _trim_start(case, load_factor):
    """Start values of a trim's unknowns: the standalone lowest-thrust trim where it exists."""
    env = case.environment
    r = feasible_or_unconstrained_trim(case.design, load_factor=load_factor, env=env)
    if r.success:
        return r.vector
    speed = case.design['speed']
    return initial_guess(speed, omega=turn_rate(speed, load_factor, env.gravity))


def _retrim_hook(case, conditions, limits):
    """A sample hook: the standalone trims of the sampled design as its trims (both drivers)."""

    def hook(prob):
        design = dict(case.design)
        design.update({n: float(prob.get_val(n)[0]) for n in case.bounds})
        for group, n in conditions:
            try:
                r = feasible_or_unconstrained_trim(
                    design, load_factor=n, env=case.environment, limits=limits
                )
            except ValueError:  # a sampled design the trim refuses
                continue
            if r.success:
                _set_trim(prob, group, r.vector, limits)
        # each sample's maneuver is solved from a cold start, not from the previous sample's
        # solution: a sample's result then does not depend on which samples were evaluated
        # before it on this process, and a parallel search equals the serial one
        for comp in prob.model.system_iter(recurse=True, typ=Maneuver):
            comp.reset()

    return hook


#: The stages of the staged drivers that do not judge by the maneuver: RandomRestart's first
#: (it leaves the operational constraints out), GlobalSearch's sampling (the maneuver time is
#: its expensive constraint, evaluated in the screen stage for the best samples only).
NO_MANEUVER_STAGES = ('unconstrained', 'sample', 'local_cheap')


def _stage_hook(prob, stage):
    """A staged driver's stage hook: no maneuver solve in a stage that does not constrain it."""
    for comp in prob.model.system_iter(recurse=True, typ=Maneuver):
        comp.active = stage not in NO_MANEUVER_STAGES


def _set_trim(prob, group, z, limits):
    # IPOPT may end a hair outside a bound (its bound relaxation): start inside the driver's
    z = np.array(z, dtype=float)
    lo, hi = limits.bounds()
    z[CONTROL_SLICE] = np.clip(z[CONTROL_SLICE], lo, hi)
    for name, sl in TRIM_SLICES.items():
        prob.set_val(f'{group}.{name}', z[sl])


def _bound(value):
    return list(value) if isinstance(value, tuple) else value


def _add_trim_design(model, group, limits):
    lo, hi = limits.bounds()
    for q in registry.TRIM_UNKNOWNS:
        lower, upper = _bound(q.lower), _bound(q.upper)
        if q.name in registry.CONTROL_UNKNOWNS:
            sl = TRIM_SLICES[q.name]
            c = slice(sl.start - CONTROL_SLICE.start, sl.stop - CONTROL_SLICE.start)
            lim_lo, lim_hi = lo[c], hi[c]
            if q.shape == 1:
                lim_lo, lim_hi = lim_lo[0], lim_hi[0]
            lower = lim_lo if q.lower is None else np.maximum(lim_lo, q.lower)
            upper = lim_hi if q.upper is None else np.minimum(lim_hi, q.upper)
        model.add_design_var(f'{group}.{q.name}', lower=lower, upper=upper, ref=_bound(q.ref))
    for q in registry.TRIM_RESIDUALS:
        model.add_constraint(f'{group}.{q.name}', equals=q.equals, ref=q.ref)


def _add_constraint(model, name, q, lower=None, upper=None, ref=None):
    lower = q.lower if lower is None else lower
    upper = q.upper if upper is None else upper
    model.add_constraint(name, lower=lower, upper=upper, ref=q.ref if ref is None else ref)


def operational_constraints(case):
    """
    The operational constraints of a case's problem (`registry.OPERATIONAL_CONDITIONS`).

    Parameters
    ----------
    case : Case
        The case.

    Returns
    -------
    list of str
        The maneuver time, and every constraint of the turn trim (its residuals, then its
        configurational constraints), by problem name.
    """
    names = [registry.MANEUVER_TIME.name] if case.maneuver is not None else []
    if case.turn_load_factor is not None:
        group = registry.TURN_TRIM
        names += [f'{group}.{q.name}' for q in registry.TRIM_RESIDUALS]
        names += [f'{group}.{q.name}' for q in registry.trim_constraints(group)]
    return names


def build_problem(
    case,
    model_options=DEFAULT_OPTIONS,
    limits=DEFAULT_LIMITS,
    driver=True,
    recorder=None,
    name=None,
    reports=False,
):
    """
    Build the OpenMDAO problem of a case.

    Parameters
    ----------
    case : Case
        The validated case (see `scmdao.problem.case.load_case`).
    model_options : ModelOptions
        Modelling options.
    limits : ControlLimits
        Control bounds of the trims.
    driver : bool
        Attach the case's driver (SLSQP, RandomRestart or GlobalSearch).
    recorder : om.CaseRecorder or None
        Recorder to attach to the driver (design variables, objective, constraints and all
        outputs of the model).
    name : str or None
        Problem name (default: the case name).
    reports : bool or path
        OpenMDAO's reports: off (default), on (True), or on and written under this directory
        (see `scmdao.core.recording.problem_options`).

    Returns
    -------
    om.Problem
        The set-up problem (``final_setup`` done), with the start design and trims loaded.

    Raises
    ------
    CaseError
        If the case (possibly edited after loading) has bad bounds or driver settings.
    """
    check_case(case)
    world = world_comm()
    parallel = world is not None
    if parallel and driver and case.driver['name'] not in ('RandomRestart', 'GlobalSearch'):
        raise CaseError(
            f'driver.name = {case.driver["name"]!r} runs one optimization, which does not '
            f'spread over {world.size} MPI processes; run it without mpiexec, or use '
            f"'RandomRestart' or 'GlobalSearch', which spread their samples over the processes"
        )
    prob = om.Problem(name=name or case.name, **problem_options(reports))
    model = prob.model
    ivc = model.add_subsystem('design', om.IndepVarComp(), promotes=['*'])
    for n in DESIGN_INPUTS:
        add_registered_output(ivc, n, val=case.design[n])
    conditions = build_model(model, case, model_options=model_options, maneuver=case.maneuver)

    for n, (lo, hi) in case.bounds.items():
        model.add_design_var(n, lower=lo, upper=hi, ref0=lo, ref=hi)
    for group, _ in conditions:
        _add_trim_design(model, group, limits)
        if case.configurational:
            for q in registry.trim_constraints(group):
                _add_constraint(model, f'{group}.{q.name}', q)
    design_cons = registry.by_name(registry.DESIGN_CONSTRAINTS)
    if case.configurational:
        for q in registry.applying(registry.CONFIGURATIONAL, registry.VEHICLE):
            _add_constraint(model, q.name, q)
        if 'fin_root_x' in case.bounds or {'cone_length', 'length', 'aft_length'} & set(
            case.bounds
        ):
            _add_constraint(model, 'fin_root_margin', design_cons['fin_root_margin'])
    if case.mass_bounds is not None:
        lo, hi = case.mass_bounds
        _add_constraint(model, 'mass', design_cons['mass'], lower=lo, upper=hi)
    for k, (lo, hi) in case.ratio_bounds.items():
        model.add_constraint(k, lower=lo, upper=hi)
    # minimize -range; the reference range sets the size of SLSQP's first steps (docs/drivers.md)
    model.add_objective('range', ref=-case.driver['objective_ref'])
    if case.maneuver is not None:
        t_max = case.maneuver['max_time']
        model.add_constraint(registry.MANEUVER_TIME.name, upper=t_max, ref=t_max)

    if driver:
        drv = case.driver
        if drv['name'] == 'RandomRestart':
            operational = operational_constraints(case)
            prob.driver = RandomRestartDriver(
                optimizer='SLSQP',
                maxiter=drv['maxiter'],
                tol=drv['tol'],
                disp=False,
                radius=drv['radius'],
                max_samples=drv['max_samples'],
                seed=drv['seed'],
                radius_from_switches=drv['radius_from_switches'],
                operational_constraints=operational,
                search_variables=list(case.bounds),
                sample_hook=_retrim_hook(case, conditions, limits),
                stage_hook=_stage_hook,
                search_batch=drv['search_batch'],
                run_parallel=parallel,
            )
        elif drv['name'] == 'GlobalSearch':
            # the maneuver time is the expensive constraint: sampled designs are judged without
            # it (the stage hook switches the maneuver off), each local run optimizes without it
            # first, and the best screened are evaluated with it. The turn is left out only in
            # the relaxed pass of polish, from the end of a run (leaving it out of the first
            # runs too made every cheap optimum violate it on C-active; docs/drivers.md).
            expensive = [registry.MANEUVER_TIME.name] if case.maneuver is not None else []
            relaxed = [n for n in operational_constraints(case) if n not in expensive]
            prob.driver = GlobalSearchDriver(
                optimizer='SLSQP',
                maxiter=drv['maxiter'],
                tol=drv['tol'],
                disp=False,
                **{k: drv[k] for k in GLOBAL_OPTIONS},
                expensive_constraints=expensive,
                relaxed_constraints=relaxed,
                search_variables=list(case.bounds),
                sample_hook=_retrim_hook(case, conditions, limits),
                stage_hook=_stage_hook,
                run_parallel=parallel,
            )
        else:
            prob.driver = RecordingScipyOptimizeDriver(
                optimizer='SLSQP', maxiter=drv['maxiter'], tol=drv['tol'], disp=False
            )
        if recorder is not None:
            add_recorders(prob.driver, recorder)
    setup_problem(prob)
    for group, n in conditions:
        _set_trim(prob, group, _trim_start(case, n), limits)
    # final setup now, so that driver variables, constraints and N2 are available at once
    prob.final_setup()
    return prob
