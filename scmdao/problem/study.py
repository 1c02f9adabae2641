"""
Running a study: the driver, the recorder, and the summary and report a user compares.

`run_study` writes into the output directory ``cases.sql`` (the driver's SqliteRecorder),
``run.log`` (one line per driver iteration, written as the run goes), ``summary.json``,
``report.md``, ``history.png`` and ``configuration.png`` (both from the recorder file alone), and an
N2 diagram to ``n2_diagrams/<case>.html``.
"""

import json
import signal
import time

import numpy as np
import openmdao.api as om

from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.core.errors import InputError, writable_dir
from scmdao.core.interrupt import RunInterrupted, interruptible
from scmdao.core.lock import locked
from scmdao.core.output import (
    PLOTS_NOTE,
    DiskFull,
    is_disk_full,
    reason,
    try_write_text,
    write_final,
    write_text_atomic,
)
from scmdao.core.parallel import world_comm
from scmdao.core.paths import check_outputs, inside
from scmdao.core.progress import start_task
from scmdao.core.recording import (
    add_recorders,
    check_recorder,
    count_driver_cases,
    new_recording_dir,
    open_reader,
    recorder_files,
    stamp_recorders,
)
from scmdao.core.work import check_case_work
from scmdao.geometry.design import DESIGN_VARIABLES, nominal_design
from scmdao.geometry.mass import mass_properties
from scmdao.performance.breguet import breguet_range
from scmdao.problem.builder import build_problem
from scmdao.problem.case import case_hash, check_case
from scmdao.problem.progress import ProgressRecorder, constraint_violations
from scmdao.problem.sensitivity import study_sensitivities
from scmdao.trim.solve import TrimError, trim

#: The files a study writes into its output folder (each checked to resolve inside it).
STUDY_OUTPUTS = (
    'cases.sql',
    'run.log',
    'summary.json',
    'report.md',
    'history.png',
    'configuration.png',
)
#: Constraint tolerance (in each constraint's own units) for a study to count as a success.
FEASIBILITY_TOL = 1e-6
#: The plots of a study (made from its recorder alone).
PLOTS = ('history.png', 'configuration.png')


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
    from scmdao.maneuver.solve import DEFAULT_INTERVALS, maneuver
    from scmdao.maneuver.transcription import ManeuverError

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


def _pct(new, old):
    if new is None or old in (None, 0):
        return 'n/a'
    return f'{100.0 * (new - old) / old:+.2f} %'


def _fmt(v, spec='.4f'):
    return 'n/a' if v is None else format(v, spec)


def write_report(summary, path):
    """
    Write the study's tables as Markdown (whole or not at all).

    Parameters
    ----------
    summary : dict
        Output of `summarize`.
    path : str or Path
        The ``report.md`` to write.
    """
    write_text_atomic(path, report_text(summary))


def report_text(summary):
    """
    The study's tables as Markdown: the text of ``report.md``.

    Parameters
    ----------
    summary : dict
        Output of `summarize`.

    Returns
    -------
    str
        The report.
    """
    s = summary
    nom = dict(nominal_design())
    lines = [
        f'# {s["case"]}',
        '',
        s.get('description', ''),
        '',
        f'Result: **{"success" if s["success"] else "FAILED"}** '
        f'(converged: {s["converged"]}, feasible: {s["feasible"]}, '
        f'max constraint violation {s["max_constraint_violation"]:.2e}); '
        f'{s["n_driver_iterations"]} driver iterations, {s["n_model_evals"]} model '
        f'evaluations, {s["wall_s"]:.1f} s.',
        '',
        *([f'The run stopped on a failed analysis: {s["error"]}', ''] if 'error' in s else []),
        '## Optimal design against its bounds',
        '',
        '| variable | nominal | lower | optimum | upper | at bound |',
        '|---|---:|---:|---:|---:|:---:|',
    ]
    for n, v in s['design'].items():
        lo, hi = s['bounds'].get(n, (None, None))
        unit = DESIGN_VARIABLES[n][1]
        lines.append(
            f'| {n} ({unit}) | {nom[n]:.4f} | {_fmt(lo)} | {v:.4f} | {_fmt(hi)} | '
            f'{"yes" if n in s["active_bounds"] else ""} |'
        )
    c = s['controls']
    lines += [
        '',
        '## Level-trim controls at the optimum',
        '',
        '| thrust delta_T (N) | cavitator delta_N (deg) | delta_F1 | delta_F2 | delta_F3 | '
        'delta_F4 (deg) | pitch (deg) |',
        '|---:|---:|---:|---:|---:|---:|---:|',
        f'| {c["thrust_N"]:.1f} | {c["cavitator_deg"]:.4f} | '
        + ' | '.join(f'{a:.4f}' for a in c['fin_deg'])
        + f' | {c["attitude_deg"][1]:.4f} |',
    ]
    if 'turn_controls' in s:
        t = s['turn_controls']
        lines += [
            '',
            f'## Turning-trim controls (n = {s["turn_load_factor"]})',
            '',
            '| thrust (N) | cavitator (deg) | delta_F1 | delta_F2 | delta_F3 | delta_F4 | '
            'roll (deg) | pitch (deg) |',
            '|---:|---:|---:|---:|---:|---:|---:|---:|',
            f'| {t["thrust_N"]:.1f} | {t["cavitator_deg"]:.4f} | '
            + ' | '.join(f'{a:.4f}' for a in t['fin_deg'])
            + f' | {t["attitude_deg"][0]:.3f} | {t["attitude_deg"][1]:.4f} |',
        ]
    p, q = s['performance'], s['nominal']
    rows = [
        ('range D (m)', 'range_m', '.1f'),
        ('maneuver time T_mocp (s)', 'maneuver_time_s', '.3f'),
        ('speed V (m/s)', 'speed_mps', '.2f'),
        ('thrust delta_T (N)', 'thrust_N', '.1f'),
        ('mass m (kg)', 'mass_kg', '.2f'),
    ]
    lines += [
        '',
        '## Performance, nominal against optimal',
        '',
        '| quantity | nominal | optimal | change |',
        '|---|---:|---:|---:|',
    ]
    for label, key, spec in rows:
        lines.append(
            f'| {label} | {_fmt(q.get(key), spec)} | {_fmt(p.get(key), spec)} | '
            f'{_pct(p.get(key), q.get(key))} |'
        )
    lines += ['', '## Constraints at the optimum', '', '| constraint | value |', '|---|---|']
    for n, v in s['constraints'].items():
        val = ', '.join(f'{x:.4g}' for x in v) if isinstance(v, list) else f'{v:.4g}'
        lines.append(f'| {n} | {val} |')
    lines += _sensitivity_lines(s.get('sensitivities'))
    tc = s['trim_check']
    lines += [
        '',
        f'Standalone lowest-thrust trim of the optimum: thrust '
        f"{_fmt(tc['thrust_N'], '.2f')} N (relative difference to the optimizer's "
        f'trim {_fmt(tc["relative_difference"], ".2e")}).',
        '',
    ]
    return '\n'.join(lines)


#: The post-optimal sensitivities of the report: summary key, label, units.
SENSITIVITY_ROWS = (
    ('dD_dTmax_m_per_s', 'maneuver time limit T_max', 'm/s'),
    ('dD_dn_m', 'turn load factor n', 'm'),
    ('dD_dmass_upper_m_per_kg', 'upper mass bound', 'm/kg'),
    ('dD_dmass_lower_m_per_kg', 'lower mass bound', 'm/kg'),
)


def _sensitivity_lines(sens):
    """The report's section on the post-optimal sensitivities."""
    if not sens:
        return []
    lines = ['', '## Post-optimal sensitivities of the range', '']
    if 'error' in sens:
        return lines + [f'Not computed: {sens["error"]}']
    lines += [
        'From the KKT multipliers at the optimum (scmdao.problem.sensitivity): the change of the '
        'optimal range per unit change of each limit, to first order; zero where the limit is '
        'not active.',
        '',
        '| limit | dD*/d(limit) |',
        '|---|---:|',
    ]
    for key, label, units in SENSITIVITY_ROWS:
        if sens.get(key) is not None:
            lines.append(f'| {label} | {sens[key]:.4g} {units} |')
    lines += [
        '',
        f'Relative KKT residual at the optimum: {sens["kkt_residual"]:.1e} (a converged local '
        'optimum has about 1e-10 or less; a larger value means the optimizer stopped short and '
        'the multipliers are estimates).',
    ]
    return lines


def write_n2(prob, n2_dir, name):
    """
    Write the N2 diagram of a set-up problem to ``n2_dir/<name>.html``.

    Parameters
    ----------
    prob : om.Problem
        The problem (after ``final_setup``).
    n2_dir : str or Path
        Output directory (created).
    name : str
        File stem and title.

    Returns
    -------
    Path
        The file written (under MPI: by the problem's rank 0; call it on every rank).
    """
    target = inside(n2_dir, f'{name}.html', option='--n2-dir')
    target.parent.mkdir(parents=True, exist_ok=True)
    om.n2(prob, outfile=str(target), show_browser=False, title=f'scmdao: {name}')
    return target


def _last_recorded_design(path):
    """The design variables of the last successful driver case in a recorder file."""
    cr = open_reader(path, '--resume', pre_load=False)  # the last cases only, not all of them
    names = cr.list_cases('driver', recurse=False, out_stream=None)
    for name in reversed(names):
        case = cr.get_case(name)
        if case.success:
            return name, case.get_design_vars(scaled=False)
    raise InputError(
        f'--resume: recorder file {str(path)!r} holds no successful driver case to resume from'
    )


def _resume_start(out, case, kind):
    """The last good design of ``out/cases.sql``, once the file is known to be this case's."""
    rec = out / 'cases.sql'
    if not rec.is_file():
        raise InputError(f'--resume: no recorder file {str(rec)!r} to resume from')
    check_recorder(rec, '--resume', kind=(kind,), case=case)
    return _last_recorded_design(rec)


def _set_start(prob, rec, design):
    """Start the resumed run from a recorded design that has this problem's design variables."""
    want = set(prob.model.get_design_vars(get_sizes=False))
    if set(design) != want:
        extra, lost = sorted(set(design) - want), want - set(design)
        raise InputError(
            f'--resume: recorder file {str(rec)!r} records the design variables of another '
            f'problem ({", ".join(extra[:4]) or "none"} not of this case, {len(lost)} of its '
            f'{len(want)} missing); allowed: a recorder of this case'
        )
    for key, val in design.items():
        val = np.asarray(val, dtype=float)
        try:
            if not np.isfinite(val).all():
                raise ValueError('not finite')
            prob.set_val(key, val)
        except ValueError as err:
            raise InputError(
                f'--resume: recorder file {str(rec)!r} records {key} = '
                f'{val.ravel()[:6].tolist()} ({err}); allowed: the finite values of a recorder '
                f'of this case'
            ) from None


def _keep_as_part(out):
    """Rename ``out/cases.sql`` to the first free ``out/cases.part<k>.sql``; its name."""
    k = 1
    while (out / f'cases.part{k}.sql').exists():
        k += 1
    part = out / f'cases.part{k}.sql'
    (out / 'cases.sql').rename(part)
    return part.name


def _stopped_summary(case, out, wall, resumed, status='interrupted', **why):
    """The summary of a run stopped by a signal or a full disk: what is recorded, how to go on."""
    rec = out / 'cases.sql'
    last = None
    n = count_driver_cases(rec) if rec.is_file() else 0
    if n:
        try:
            name, dvs = _last_recorded_design(rec)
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


def run_study(
    case,
    out_dir,
    quiet=False,
    n2_dir='n2_diagrams',
    opts=DEFAULT_OPTIONS,
    resume=False,
    kind='study',
    reports=False,
    allow_large=False,
    progress=None,
):
    """
    Run a case's driver with a recorder and write its summary, report and N2 diagram.

    Everything is checked before anything in ``out_dir`` is touched: the case, that ``out_dir``
    and ``n2_dir`` can be written, and (with ``resume``) that ``out_dir/cases.sql`` is a recorder
    of this case. The run then holds the directory's lock (``out_dir/.scmdao.lock``, see
    `scmdao.core.lock`): a second run into the same directory is refused.

    Parameters
    ----------
    case : Case
        The validated case.
    out_dir : str or Path
        Output directory (created).
    quiet : bool
        No progress lines (``out_dir/run.log`` has them all the same).
    n2_dir : str, Path or None
        Directory of the N2 diagram ``<case>.html``; None for no diagram.
    opts : ModelOptions
        Model options.
    resume : bool
        Continue an interrupted run: start the driver from the last successful case recorded in
        ``out_dir/cases.sql``. That file is kept, renamed ``cases.part<k>.sql``, and the resumed
        run records into a new ``cases.sql``: no recorded case is lost.
    kind : str
        What the recorder is stamped as: ``study``, or ``sweep`` for a point of a sweep.
    reports : bool
        Write OpenMDAO's reports (`scmdao.core.recording.REPORTS`) under ``out_dir``
        (``out_dir/<case>_out/reports``).
    allow_large : bool
        Allow sizes of the case above their soft limits (`scmdao.core.work`; ``--yes``).
    progress : scmdao.core.progress.Display or None
        Where the progress goes: a status line per stage of the driver and a summary line as
        each ends (every iteration's line too if it is verbose). None: one line per driver
        iteration on stdout, unless ``quiet``. Every iteration's line is written to
        ``out_dir/run.log`` in any case.

    Returns
    -------
    dict or None
        The summary (also written to ``summary.json``); None on MPI ranks other than 0.

    Raises
    ------
    InputError
        On a bad case, output directory, N2 directory or recorder to resume from, or when
        another run holds the directory.
    RunInterrupted
        On SIGINT or SIGTERM, after the recorder is closed and ``summary.json`` written with
        ``status: "interrupted"``.
    """
    check_case(case)
    check_case_work(case, allow_large)
    if resume and case.driver['name'] == 'GlobalSearch':
        # a resume starts the driver from the last recorded design; GlobalSearch does not start
        # from a design (it samples the whole box), so it would redo every stage
        raise InputError(
            f'--resume: case {case.name!r} uses driver GlobalSearch, which cannot continue a '
            'run (its stages do not start from a design); run it again without --resume (the '
            'same seed gives the same run)'
        )
    comm = world_comm()
    if comm is not None and resume:
        raise InputError('--resume is for serial runs; run the resumed study without mpiexec')
    out = check_outputs(writable_dir('--out', out_dir), STUDY_OUTPUTS)
    if n2_dir is not None:
        check_outputs(writable_dir('--n2-dir', n2_dir), [f'{case.name}.html'], '--n2-dir')
    with locked(out, comm), interruptible():
        return _run_locked(case, out, quiet, n2_dir, opts, resume, kind, comm, reports, progress)


def _run_locked(case, out, quiet, n2_dir, opts, resume, kind, comm, reports=False, progress=None):
    parallel = comm is not None
    rank = comm.rank if parallel else 0
    start = _resume_start(out, case, kind) if resume else None
    prob = build_problem(
        case, model_options=opts, driver=True, recorder=None, reports=out if reports else False
    )
    resumed = None
    if start is not None:
        _set_start(prob, out / 'cases.sql', start[1])  # checked before anything is renamed
        resumed = {'file': _keep_as_part(out), 'case': start[0]}
    # the run owns the directory and everything is checked: now clear the earlier run's files
    new_recording_dir(
        out, comm, clear=True, stale=('summary.json', 'report.md', *PLOTS, PLOTS_NOTE)
    )
    add_recorders(prob.driver, om.SqliteRecorder(str(inside(out, 'cases.sql'))))
    # on every rank (recorders must match): every iteration's line into run.log (a resumed run
    # goes on with it), shown on rank 0 only, as today's line per iteration or by the display
    shown = rank == 0 and not quiet
    progress_recorder = ProgressRecorder(
        echo=shown and progress is None,
        label=f'[{case.name}] ',
        log=inside(out, 'run.log'),
        append=resumed is not None,
        display=progress if shown else None,
        feasibility_tol=FEASIBILITY_TOL,
    )
    add_recorders(prob.driver, progress_recorder)
    t0 = time.perf_counter()
    error = interrupted = full = None
    try:
        prob.final_setup()
        stamp_recorders(out, comm, kind, case)
        if n2_dir is not None:
            write_n2(prob, n2_dir, case.name)  # on every rank: om.n2 gathers, its root writes
        t0 = time.perf_counter()
        prob.run_driver()
        progress_recorder.finish_stage(prob.driver)
    except om.AnalysisError as err:
        # ScipyOptimizeDriver (SLSQP) cannot back off from a failed analysis: the run ends here.
        # Every case evaluated so far is in cases.sql; the summary says why the run stopped.
        error = str(err)
        prob.driver.result.success = False
        progress_recorder.finish_stage(result='stopped on a failed analysis')
    except RunInterrupted as err:
        interrupted = err
    except Exception as err:
        if not is_disk_full(err):
            raise
        full = err  # every case recorded before is committed: sqlite rolls back the one that failed
    finally:
        prob.cleanup()  # closes the recorders: every case recorded so far stays readable
    wall = time.perf_counter() - t0
    if full is not None:
        raise _disk_full(case, out, full, wall, resumed, rank)
    done = []  # the summary's path once the result is final: no summary may replace it
    if interrupted is None:
        try:
            return _finish(prob, case, out, opts, wall, error, resumed, comm, done)
        except RunInterrupted as err:
            if done:  # the summary is final (a second signal may have cut the note short)
                err.out_dir = out
                err.detail = getattr(err, 'detail', None) or f'; {done[0]} is complete and final'
                raise
            interrupted = err
    if rank == 0:
        s = _stopped_summary(
            case, out, wall, resumed, signal=signal.Signals(interrupted.signum).name
        )
        try_write_text(inside(out, 'summary.json'), json.dumps(s, indent=2))
        interrupted.summary, interrupted.out_dir = s, out
    raise interrupted


def _disk_full(case, out, err, wall, resumed, rank):
    """
    The `DiskFull` of a study whose disk filled up, after writing what it can.

    Every case recorded before is readable. A recorder left without a case (the disk filled
    while it was set up) is removed, and the file a resume had kept as a part is put back; the
    summary (``status: "disk_full"``) is written if the disk lets it.
    """
    rec = out / 'cases.sql'
    if rank != 0:
        return DiskFull(f'disk full: {reason(err)}', out)
    n = count_driver_cases(rec) if rec.is_file() else 0
    if n == 0:
        rec.unlink(missing_ok=True)
        if resumed is not None:
            (out / resumed['file']).rename(rec)
    s = _stopped_summary(case, out, wall, resumed, status='disk_full', error=reason(err))
    if n == 0 and resumed is None:  # nothing to resume from: the same run again
        s['resume'] = s['resume'].removesuffix(' --resume')
    wrote = try_write_text(out / 'summary.json', json.dumps(s, indent=2))
    kept = f'the {n} cases recorded are kept in {rec}' if n else 'no case was recorded'
    return DiskFull(
        f'disk full ({reason(err)}) in {out}: {kept}; '
        + ('summary.json says disk_full' if wrote else 'no summary.json could be written')
        + f'; free some space, then: {s["resume"]}',
        out,
    )


def _finish(prob, case, out, opts, wall, error, resumed, comm, done):
    """Summary, report and plots of a run whose driver has returned (`write_final`)."""
    parallel = comm is not None
    rank = comm.rank if parallel else 0
    per_rank = None
    if parallel:
        man = getattr(prob.model, 'maneuver', None)
        per_rank = comm.gather(
            (int(prob.model.iter_count), int(man.n_solves) if man is not None else 0), root=0
        )
        comm.barrier()
        if rank != 0:
            return None
    summary = summarize(prob, case, wall, opts)
    if per_rank is not None:
        summary['mpi'] = {
            'ranks': comm.size,
            'model_copies': prob.driver.model_copies,
            'model_evals_per_rank': [e for e, _ in per_rank],
            'maneuver_solves_per_rank': [m for _, m in per_rank],
            'recorder_files': [f.name for f in recorder_files(out / 'cases.sql')],
        }
    if resumed is not None:
        summary['resumed_from'] = resumed
    if error is not None:
        # the model's outputs are those of the failed evaluation: report no numbers for them
        summary['success'] = summary['converged'] = summary['feasible'] = False
        summary['error'] = error
        summary['performance'] = {k: None for k in summary['performance']}
        summary['constraints'] = {}
    from scmdao.problem.plots import write_plots

    # history.png and configuration.png from cases.sql; a plot never costs the summary
    write_final(
        out,
        [
            (inside(out, 'summary.json'), json.dumps(summary, indent=2)),
            (inside(out, 'report.md'), report_text(summary)),
        ],
        lambda: write_plots(out / 'cases.sql', out),
        list(PLOTS),
        f'scmdao plot {out / "cases.sql"}',
        done,
    )
    return summary


def run_sweep(
    case,
    out_dir,
    quiet=False,
    n2_dir='n2_diagrams',
    opts=DEFAULT_OPTIONS,
    reports=False,
    allow_large=False,
    progress=None,
):
    """
    Run a case once per maximum maneuver time of its ``[sweep]``, tightest last.

    The points run from the tightest limit to the loosest, each from the previous optimum (a
    continuation in T_max: a design that meets a tighter limit is a feasible start for a looser
    one). For each T_max the best feasible design of the whole sweep is reported, with the run
    that found it; a T_max that no run could meet is reported as infeasible, with no optimum. Writes
    ``out_dir/tmax_<T>/`` for each point and ``out_dir/sweep.json`` and ``sweep.md``.

    Parameters
    ----------
    case : Case
        A case with ``sweep`` and a maneuver constraint.
    out_dir : str or Path
        Output directory.
    quiet : bool
        No progress lines.
    n2_dir : str, Path or None
        Directory of the sweep's N2 diagram ``<case>.html`` (one model serves every point).
    opts : ModelOptions
        Model options.
    reports : bool
        Write OpenMDAO's reports of each point under its directory.
    allow_large : bool
        Allow sizes of the case (its sweep, grid and samples) above their soft limits.
    progress : scmdao.core.progress.Display or None
        The progress display: a status line of the sweep (points done, infeasible ones, time
        left) above that of the running point's stage (`run_study`).

    Returns
    -------
    list of dict
        One row per T_max: ``max_time_s``, ``success``, ``range_m``, ``maneuver_time_s``,
        ``design``, ``out``.
    """
    check_case(case)
    check_case_work(case, allow_large)
    if case.sweep is None:
        raise InputError(f'case {case.name!r} has no [sweep]; run it with run_study')
    out = writable_dir('--out', out_dir)
    if n2_dir is not None:
        writable_dir('--n2-dir', n2_dir)
    comm = world_comm()
    with locked(out, comm), interruptible():
        return _sweep_locked(case, out, quiet, n2_dir, opts, comm, reports, progress)


def _sweep_locked(case, out, quiet, n2_dir, opts, comm, reports=False, progress=None):
    import copy

    rank = comm.rank if comm is not None else 0
    task = start_task(
        progress if rank == 0 and not quiet else None,
        f'[{case.name}] sweep',
        'points',
        len(case.sweep),
        exact=True,
        failed_label='infeasible',
    )
    if n2_dir is not None:
        # collective under MPI (setup, and om.n2's gathering): every rank calls, rank 0 writes
        write_n2(build_problem(case, model_options=opts, driver=False), n2_dir, case.name)
    rows, start = [], dict(case.design)
    # tightest limit first: each optimum is then a feasible start for the next, looser, limit
    for k, tmax in enumerate(sorted(case.sweep)):
        point = copy.deepcopy(case)
        point.sweep = None
        point.maneuver['max_time'] = tmax
        point.design = dict(start)
        point.name = f'{case.name}_tmax_{tmax:g}'
        sub = inside(out, f'tmax_{tmax:g}')
        try:
            s = run_study(
                point,
                sub,
                quiet,
                None,
                opts,
                kind='sweep',
                reports=reports,
                allow_large=True,
                progress=progress,
            )
        except RunInterrupted as err:
            task.finish('stopped')
            if rank == 0:
                done = {
                    'case': case.name,
                    'status': 'interrupted',
                    'signal': signal.Signals(err.signum).name,
                    'interrupted_at_max_time_s': tmax,
                    'interrupted_point': str(sub),
                    'points_done': rows,
                }
                try_write_text(inside(out, 'summary.json'), json.dumps(done, indent=2))
                err.out_dir = out
            raise
        if comm is not None:
            # under MPI rank 0 has the summary; every rank starts the next point from it
            s = comm.bcast(s, root=0)
        ok = bool(s['success'])
        task.update(done=k + 1, failed=task.failed + (not ok))
        rows.append(
            {
                'max_time_s': tmax,
                'success': ok,
                'status': 'optimum'
                if ok
                else 'infeasible: no design found that meets every '
                'constraint (see its summary.json)',
                'range_m': s['performance']['range_m'] if ok else None,
                'maneuver_time_s': s['performance']['maneuver_time_s'] if ok else None,
                'design': s['design'] if ok else None,
                'out': str(sub),
            }
        )
        if ok:
            start.update(s['design'])
    # A design that meets a tighter limit meets every looser one: report for each T_max the best
    # feasible design of the sweep, and say which run found it (the local optimizer may not).
    for r in rows:
        better = [
            q
            for q in rows
            if q['success']
            and q['maneuver_time_s'] <= r['max_time_s'] + 1e-6
            and (not r['success'] or q['range_m'] > r['range_m'])
        ]
        if better:
            b = max(better, key=lambda q: q['range_m'])
            r.update(
                {
                    'success': True,
                    'status': f'optimum (best design of the run at T_max = {b["max_time_s"]:g} s)',
                    'range_m': b['range_m'],
                    'maneuver_time_s': b['maneuver_time_s'],
                    'design': b['design'],
                }
            )
    task.finish()
    order = {t: i for i, t in enumerate(case.sweep)}
    rows.sort(key=lambda q: order[q['max_time_s']])
    if rank != 0:
        return rows
    write_text_atomic(inside(out, 'sweep.json'), json.dumps(rows, indent=2))
    lines = [
        f'# {case.name}: optimal range against the maneuver time limit',
        '',
        '| T_max (s) | result | range D (m) | T_mocp (s) | d_c (m) | V (m/s) |',
        '|---:|---|---:|---:|---:|---:|',
    ]
    for r in rows:
        d = r['design'] or {}
        lines.append(
            f'| {r["max_time_s"]:g} | {r["status"] if r["success"] else "**infeasible**"} | '
            f'{_fmt(r["range_m"], ".1f")} | {_fmt(r["maneuver_time_s"], ".3f")} | '
            f'{_fmt(d.get("cavitator_diameter"), ".4f")} | {_fmt(d.get("speed"), ".2f")} |'
        )
    write_text_atomic(inside(out, 'sweep.md'), '\n'.join(lines) + '\n')
    return rows
