"""
The assembled OpenMDAO problem of a case (SPEC section 8).

    design (IVC) -> geometry -> cavity -> level_trim [-> turn_trim] -> range

Every design variable and fixed parameter is promoted under its physical name; the trim unknowns
live in each trim group (``level_trim.thrust``, ``turn_trim.attitude``, ...) and are driver
design variables, with the trim residuals as equality constraints, as in the reference.
"""

import numpy as np
import openmdao.api as om

from scmdao.cavity.cavity_comp import Cavity
from scmdao.core.options import (
    declare_environment,
    declare_load_factor,
    declare_model_options,
)
from scmdao.core.parallel import world_comm
from scmdao.core.recording import add_recorders, problem_options
from scmdao.drivers.random_restart import RandomRestartDriver, RecordingScipyOptimizeDriver
from scmdao.dynamics.limits import DEFAULT_LIMITS
from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.maneuver.solve import DEFAULT_INTERVALS
from scmdao.performance.breguet import BreguetRange
from scmdao.problem.case import CaseError, check_case
from scmdao.trim.residuals import initial_guess, turn_rate
from scmdao.trim.solve import feasible_or_unconstrained_trim
from scmdao.trim.trim_comp import TRIM_INPUTS, Trim

#: Scaling references of the trim unknowns and residuals.
_TRIM_REF = {
    'attitude': [1.0, 0.01, 1.0],
    'body_velocity': [100.0, 1.0, 1.0],
    'body_rates': 0.1,
    'thrust': 1e4,
    'cavitator_angle': 0.1,
    'fin_angles': 0.01,
}
_RESIDUAL_REF = {
    'force_residual': 1e3,
    'moment_residual': 1e3,
    'velocity_residual': 10.0,
    'rate_residual': 0.1,
    'sideslip': 10.0,
}


class TrimGroup(om.Group):
    """A flight condition: its trim unknowns (an IVC) and its `Trim` component."""

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)

    def setup(self):
        """Add the unknowns and the residual component."""
        ivc = self.add_subsystem('unknowns', om.IndepVarComp(), promotes=['*'])
        for n, (size, units, desc) in TRIM_INPUTS.items():
            ivc.add_output(n, val=np.zeros(size), units=units, desc=desc)
        self.add_subsystem(
            'trim',
            Trim(
                load_factor=self.options['load_factor'],
                environment=self.options['environment'],
                model_options=self.options['model_options'],
            ),
            promotes=['*'],
        )


def _trim_start(case, load_factor):
    """Start values of a trim's unknowns: the standalone lowest-thrust trim where it exists."""
    env = case.environment
    r = feasible_or_unconstrained_trim(case.design, load_factor=load_factor, env=env)
    if r.success:
        return r.vector
    speed = case.design['speed']
    return initial_guess(speed, omega=turn_rate(speed, load_factor, env.gravity))


def _retrim_hook(case, conditions, limits):
    """A RandomRestart sample hook: the standalone trims of the sampled design as its trims."""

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


def _stage_hook(prob, stage):
    """A RandomRestart stage hook: no maneuver solve in the stage that does not constrain it."""
    for comp in prob.model.system_iter(recurse=True, typ=Maneuver):
        comp.active = stage != 'unconstrained'


def _set_trim(prob, group, z, limits):
    # IPOPT may end a hair outside a bound (its bound relaxation): start inside the driver's
    z = np.array(z, dtype=float)
    lo, hi = limits.bounds()
    z[9:15] = np.clip(z[9:15], lo, hi)
    prob.set_val(f'{group}.attitude', z[0:3])
    prob.set_val(f'{group}.body_velocity', z[3:6])
    prob.set_val(f'{group}.body_rates', z[6:9])
    prob.set_val(f'{group}.thrust', z[9])
    prob.set_val(f'{group}.cavitator_angle', z[10])
    prob.set_val(f'{group}.fin_angles', z[11:15])


def _add_trim_design(model, group, limits):
    lo, hi = limits.bounds()
    model.add_design_var(
        f'{group}.attitude',
        lower=[-np.pi / 2, -0.5, -np.pi],
        upper=[np.pi / 2, 0.5, np.pi],
        ref=_TRIM_REF['attitude'],
    )
    model.add_design_var(
        f'{group}.body_velocity',
        lower=[1.0, -50.0, -50.0],
        upper=[400.0, 50.0, 50.0],
        ref=_TRIM_REF['body_velocity'],
    )
    model.add_design_var(f'{group}.body_rates', lower=-5.0, upper=5.0, ref=_TRIM_REF['body_rates'])
    # thrust stays away from 0 so that the Breguet range (1/thrust) stays finite on any step
    model.add_design_var(
        f'{group}.thrust', lower=max(lo[0], 1000.0), upper=hi[0], ref=_TRIM_REF['thrust']
    )
    model.add_design_var(
        f'{group}.cavitator_angle', lower=lo[1], upper=hi[1], ref=_TRIM_REF['cavitator_angle']
    )
    model.add_design_var(
        f'{group}.fin_angles', lower=lo[2:], upper=hi[2:], ref=_TRIM_REF['fin_angles']
    )
    for name, ref in _RESIDUAL_REF.items():
        model.add_constraint(f'{group}.{name}', equals=0.0, ref=ref)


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
        Attach the case's driver (ScipyOptimizeDriver SLSQP).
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
    env = case.environment
    world = world_comm()
    parallel = world is not None
    if parallel and driver and case.driver['name'] != 'RandomRestart':
        raise CaseError(
            f'driver.name = {case.driver["name"]!r} runs one optimization, which does not '
            f'spread over {world.size} MPI processes; run it without mpiexec, or use '
            f"'RandomRestart', whose search spreads its samples over the processes"
        )
    prob = om.Problem(name=name or case.name, **problem_options(reports))
    model = prob.model
    ivc = model.add_subsystem('design', om.IndepVarComp(), promotes=['*'])
    for n, (units, desc) in DESIGN_INPUTS.items():
        ivc.add_output(n, val=case.design[n], units=units, desc=desc)
    model.add_subsystem('geometry', GeometryMass(), promotes=['*'])
    model.add_subsystem('cavity', Cavity(environment=env), promotes=['*'])
    conditions = [('level_trim', 1.0)]
    if case.turn_load_factor is not None:
        conditions.append(('turn_trim', case.turn_load_factor))
    shared = [*DESIGN_INPUTS, 'mass', 'x_cm', 'inertia_axial', 'inertia_transverse']
    for group, n in conditions:
        model.add_subsystem(
            group,
            TrimGroup(load_factor=n, environment=env, model_options=model_options),
            promotes_inputs=shared,
        )
    model.add_subsystem(
        'performance', BreguetRange(), promotes_inputs=['speed', 'mass'], promotes_outputs=['range']
    )
    model.connect('level_trim.thrust', 'performance.thrust')

    for n, (lo, hi) in case.bounds.items():
        model.add_design_var(n, lower=lo, upper=hi, ref0=lo, ref=hi)
    for group, _ in conditions:
        _add_trim_design(model, group, limits)
        if case.configurational:
            model.add_constraint(f'{group}.fin_immersion', lower=0.0, ref=0.1)
            model.add_constraint(f'{group}.planing_margin', upper=0.0, ref=0.01)
    if case.configurational:
        model.add_constraint('cavity_clearance', upper=0.0, ref=0.01)
        if 'fin_root_x' in case.bounds or {'cone_length', 'length', 'aft_length'} & set(
            case.bounds
        ):
            model.add_constraint('fin_root_margin', lower=0.0, ref=1.0)
    if case.mass_bounds is not None:
        model.add_constraint(
            'mass', lower=case.mass_bounds[0], upper=case.mass_bounds[1], ref=150.0
        )
    for k, (lo, hi) in case.ratio_bounds.items():
        model.add_constraint(k, lower=lo, upper=hi)
    # minimize -range; the reference range sets the size of SLSQP's first steps (docs/drivers.md)
    model.add_objective('range', ref=-case.driver['objective_ref'])

    if case.maneuver is not None:
        man = case.maneuver
        model.add_subsystem(
            'maneuver',
            Maneuver(
                heading_change_deg=man['heading_change_deg'],
                intervals=man.get('intervals', DEFAULT_INTERVALS),
                environment=env,
                model_options=model_options,
            ),
            promotes_inputs=list(DESIGN_INPUTS),
            promotes_outputs=['maneuver_time'],
        )
        model.add_constraint('maneuver_time', upper=man['max_time'], ref=man['max_time'])

    if driver:
        drv = case.driver
        if drv['name'] == 'RandomRestart':
            operational = ['maneuver_time'] if case.maneuver is not None else []
            if case.turn_load_factor is not None:
                operational += [f'turn_trim.{k}' for k in _RESIDUAL_REF]
                operational += ['turn_trim.fin_immersion', 'turn_trim.planing_margin']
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
        else:
            prob.driver = RecordingScipyOptimizeDriver(
                optimizer='SLSQP', maxiter=drv['maxiter'], tol=drv['tol'], disp=False
            )
        if recorder is not None:
            add_recorders(prob.driver, recorder)
    prob.setup()
    for group, n in conditions:
        _set_trim(prob, group, _trim_start(case, n), limits)
    # final setup now, so that driver variables, constraints and N2 are available at once
    prob.final_setup()
    return prob
