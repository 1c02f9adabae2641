"""
The summary of a study (the content of ``summary.json``): its result and the re-solves beside it.

`summarize` reads a finished run's problem: the optimum, its controls, constraints and active
bounds, and the post-optimal sensitivities (`scmdao.problem.sensitivity`). Beside it, it re-solves
what the summary compares the optimum with: the nominal design's level-flight `performance` (and
its maneuver time), and the standalone lowest-thrust trim of the optimum (``trim_check``).
`stopped_summary` is the summary of a run stopped by a signal or a full disk: what is recorded,
and the command that goes on.
"""

import numpy as np
import openmdao.api as om

from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.core.errors import InputError
from scmdao.core.recording import count_driver_cases
from scmdao.core.rundir import last_recorded_design
from scmdao.geometry.design import DESIGN_VARIABLES, nominal_design
from scmdao.geometry.mass import mass_properties
from scmdao.maneuver.solve import DEFAULT_INTERVALS, maneuver
from scmdao.maneuver.transcription import ManeuverError
from scmdao.performance.breguet import breguet_range
from scmdao.problem.case import case_hash
from scmdao.problem.progress import constraint_violations
from scmdao.problem.sensitivity import study_sensitivities
from scmdao.trim.solve import TrimError, trim

#: Constraint tolerance (in each constraint's own units) for a study to count as a success.
FEASIBILITY_TOL = 1e-6


def performance(design, env, opts=DEFAULT_OPTIONS):
    """
    Level-flight performance of a design from its standalone lowest-thrust trim.

    Parameters
    ----------
    design : Mapping
        The design.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.

    Returns
    -------
    dict
        ``range_m``, ``speed_mps``, ``thrust_N``, ``mass_kg`` and ``trim_feasible``; ``None``
        values (and the reason under ``error``) when no feasible trim exists.
    """
    mp = mass_properties(design)
    try:
        tr = trim(design, env=env, opts=opts)
    except TrimError as err:
        return {
            'range_m': None,
            'speed_mps': design['speed'],
            'thrust_N': None,
            'mass_kg': mp.mass,
            'trim_feasible': False,
            'error': str(err),
        }
    return {
        'range_m': float(breguet_range(design['speed'], mp.mass, tr.thrust)),
        'speed_mps': float(design['speed']),
        'thrust_N': float(tr.thrust),
        'mass_kg': float(mp.mass),
        'trim_feasible': True,
    }


def _maneuver_time(design, case, opts):
    """The maneuver time of a design under the case's maneuver settings (None if it fails)."""
    man = case.maneuver
    try:
        r = maneuver(
            design,
            heading_change_deg=man['heading_change_deg'],
            intervals=man.get('intervals', DEFAULT_INTERVALS),
            env=case.environment,
            opts=opts,
        )
    except ManeuverError:
        return None
    return float(r.objective)


def _controls(prob, group):
    return {
        'thrust_N': float(prob.get_val(f'{group}.thrust')[0]),
        'cavitator_deg': float(np.rad2deg(prob.get_val(f'{group}.cavitator_angle')[0])),
        'fin_deg': [float(a) for a in np.rad2deg(prob.get_val(f'{group}.fin_angles'))],
        'attitude_deg': [float(a) for a in np.rad2deg(prob.get_val(f'{group}.attitude'))],
    }


def _tolist(v):
    """A value as a float, or a list of floats if it has more than one element."""
    v = np.asarray(v, dtype=float).ravel()
    return float(v[0]) if v.size == 1 else [float(x) for x in v]


def summarize(prob, case, wall_s, opts=DEFAULT_OPTIONS):
    """
    Build the summary of a finished run (the content of ``summary.json``).

    Parameters
    ----------
    prob : om.Problem
        The problem after ``run_driver``.
    case : Case
        Its case.
    wall_s : float
        Wall time of the run (s).
    opts : ModelOptions
        Model options used.

    Returns
    -------
    dict
        The summary (see the README for the keys).
    """
    driver = prob.driver
    design = {n: float(prob.get_val(n)[0]) for n in DESIGN_VARIABLES}
    viol = constraint_violations(driver)
    feasible = all(v <= FEASIBILITY_TOL for v, _ in viol.values())
    converged = bool(driver.result.success)
    cons = {n: _tolist(v) for n, v in driver.get_constraint_values(driver_scaling=False).items()}
    active = []
    for n, (lo, hi) in case.bounds.items():
        tol = 1e-6 * max(1.0, abs(hi - lo))
        if abs(design[n] - lo) <= tol or abs(design[n] - hi) <= tol:
            active.append(n)
    thrust = float(prob.get_val('level_trim.thrust')[0])
    summary = {
        'case': case.name,
        'description': case.description,
        'status': 'complete',
        'success': converged and feasible,
        'converged': converged,
        'feasible': feasible,
        'max_constraint_violation': max((v for v, _ in viol.values()), default=0.0),
        'design': design,
        'bounds': {n: list(b) for n, b in case.bounds.items()},
        'controls': _controls(prob, 'level_trim'),
        'performance': {
            'range_m': float(prob.get_val('range')[0]),
            'speed_mps': design['speed'],
            'thrust_N': thrust,
            'mass_kg': float(prob.get_val('mass')[0]),
            'maneuver_time_s': (
                float(prob.get_val('maneuver_time')[0]) if case.maneuver is not None else None
            ),
        },
        'constraints': cons,
        'active_bounds': active,
        'n_model_evals': int(prob.model.iter_count),
        'n_driver_iterations': int(driver.iter_count),
        'n_maneuver_solves': (
            int(prob.model.maneuver.n_solves) if case.maneuver is not None else 0
        ),
        'wall_s': float(wall_s),
    }
    if case.turn_load_factor is not None:
        summary['turn_controls'] = _controls(prob, 'turn_trim')
        summary['turn_load_factor'] = case.turn_load_factor
    nominal = dict(nominal_design())
    summary['nominal'] = performance(nominal, case.environment, opts)
    if case.maneuver is not None:
        summary['nominal']['maneuver_time_s'] = _maneuver_time(nominal, case, opts)
    if hasattr(driver, 'stage_summary'):
        summary['stages'] = driver.stage_summary
        if hasattr(driver, 'radius_used'):  # RandomRestart's
            summary['radius'] = driver.radius_used
    # The standalone trim of the optimum, to compare with the optimizer's trim unknowns.
    full = dict(case.design)
    full.update(design)
    check = performance(full, case.environment, opts)
    summary['trim_check'] = {
        'thrust_N': check['thrust_N'],
        'relative_difference': (
            None if check['thrust_N'] is None else abs(check['thrust_N'] - thrust) / thrust
        ),
    }
    summary['sensitivities'] = _sensitivities(prob, case)
    return summary


def _sensitivities(prob, case):
    """The post-optimal sensitivities, or the reason they could not be computed."""
    try:
        return study_sensitivities(prob, case)
    except (om.AnalysisError, ValueError, np.linalg.LinAlgError) as e:
        return {'error': f'{type(e).__name__}: {e}'}


def stopped_summary(case, out, wall, resumed, status='interrupted', **why):
    """
    The summary of a run stopped by a signal or a full disk: what is recorded, how to go on.

    Parameters
    ----------
    case : Case
        The case of the run.
    out : Path
        Its output directory.
    wall : float
        Wall time of the run (s).
    resumed : dict or None
        What the run was resumed from (``resumed_from``), if it was.
    status : str
        ``interrupted`` or ``disk_full``.
    **why
        What stopped it (``signal``, ``error``), put after ``status``.

    Returns
    -------
    dict
        The summary: the cases recorded, the last one's design and the command to go on.
    """
    rec = out / 'cases.sql'
    last = None
    n = count_driver_cases(rec) if rec.is_file() else 0
    if n:
        try:
            name, dvs = last_recorded_design(rec)
            last = {'case': name, 'design': {k: _tolist(v) for k, v in dvs.items()}}
        except InputError:
            pass
    s = {
        'case': case.name,
        'description': case.description,
        'status': status,
        **why,
        'success': False,
        'n_recorded_cases': n,
        'last_recorded': last,
        'recorder': str(rec),
        # GlobalSearch cannot resume (run_study): its way on is the same run again
        'resume': f'scmdao run {case.source or case.name + ".toml"} --out {out}'
        + ('' if case.driver['name'] == 'GlobalSearch' else ' --resume'),
        'case_hash': case_hash(case),
        'wall_s': float(wall),
    }
    if resumed is not None:
        s['resumed_from'] = resumed
    return s
