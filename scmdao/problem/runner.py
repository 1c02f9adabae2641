"""
Running a study: the driver, the recorder, and the summary and report a user compares.

`run_study` checks everything first, then holds the directory's lock (`scmdao.core.rundir`) and
writes into the output directory ``cases.sql`` (the driver's SqliteRecorder), ``run.log`` (one
line per driver iteration, written as the run goes), ``summary.json``
(`scmdao.problem.summary`), ``report.md`` (`scmdao.problem.report`), ``history.png`` and
``configuration.png`` (both from the recorder file alone), and an N2 diagram to
``n2_diagrams/<case>.html`` (`scmdao.problem.n2`). A run stopped by a signal or a full disk
writes the summary of what it recorded, and ``--resume`` continues it (`scmdao.core.rundir`).
"""

import json
import signal
import time

import openmdao.api as om

from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.core.errors import InputError, writable_dir
from scmdao.core.interrupt import RunInterrupted, interruptible
from scmdao.core.output import (
    PLOTS_NOTE,
    DiskFull,
    is_disk_full,
    reason,
    try_write_text,
    write_final,
)
from scmdao.core.parallel import world_comm
from scmdao.core.paths import check_outputs, inside
from scmdao.core.recording import (
    add_recorders,
    count_driver_cases,
    new_recording_dir,
    recorder_files,
    stamp_recorders,
)
from scmdao.core.rundir import keep_as_part, locked, resume_start, set_start
from scmdao.core.work import check_case_work
from scmdao.problem.builder import build_problem
from scmdao.problem.case import check_case
from scmdao.problem.figure_data import figure_data
from scmdao.problem.n2 import write_n2
from scmdao.problem.progress import ProgressRecorder
from scmdao.problem.report import report_text
from scmdao.problem.summary import FEASIBILITY_TOL, stopped_summary, summarize

#: The files a study writes into its output folder (each checked to resolve inside it).
STUDY_OUTPUTS = (
    'cases.sql',
    'run.log',
    'summary.json',
    'report.md',
    'history.png',
    'configuration.png',
)
#: The plots of a study (made from its recorder alone).
PLOTS = ('history.png', 'configuration.png')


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
    `scmdao.core.rundir`): a second run into the same directory is refused.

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
    start = resume_start(out, case, kind) if resume else None
    prob = build_problem(
        case, model_options=opts, driver=True, recorder=None, reports=out if reports else False
    )
    resumed = None
    if start is not None:
        set_start(prob, out / 'cases.sql', start[1])  # checked before anything is renamed
        resumed = {'file': keep_as_part(out), 'case': start[0]}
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
        s = stopped_summary(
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
    s = stopped_summary(case, out, wall, resumed, status='disk_full', error=reason(err))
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
    # what the figures draw, computed once here (plots only read and draw)
    summary['figures'] = figure_data(out / 'cases.sql', case.environment, opts)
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
