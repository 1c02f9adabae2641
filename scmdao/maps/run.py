"""
Run a design-space map: build, evaluate every point (in parallel under MPI), read back, plot.

Serial: ``scmdao map CASE --grid 21x21 --out DIR``. Parallel: ``mpiexec -n K scmdao map ...``;
the points are spread over the ranks by `MapDriver` (``run_parallel``, ``procs_per_model``),
each rank records ``DIR/cases.sql_<rank>``, and rank 0 reads them together and writes the same
``map.json`` and plots as a serial run.

``scmdao map ... --resume`` continues an interrupted (or killed) map: the points already recorded,
successful and failed alike, are kept in ``DIR/cases.part<k>.sql`` and only the missing grid
points are evaluated, into a new ``DIR/cases.sql``; `read_map` reads all the parts together.
"""

import json
import signal
import time
from pathlib import Path

import numpy as np
import openmdao.api as om

from scmdao.core.errors import InputError, integer, number, writable_dir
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
from scmdao.core.paths import check_outputs, default_out, inside
from scmdao.core.progress import start_task
from scmdao.core.recording import check_recorder, new_recording_dir, stamp_recorders
from scmdao.core.rundir import keep_as_part, locked
from scmdao.core.work import check, estimate
from scmdao.maps.model import MapError, build_map_problem, map_grid, map_max_times
from scmdao.maps.plots import write_map_plots
from scmdao.maps.progress import progress_printer
from scmdao.maps.reader import best_points, map_files, map_recorder_stems, read_map, read_points
from scmdao.problem.case import case_hash, check_case

#: The plots of a map (made from its recorder alone).
PLOTS = ('map_range.png', 'map_maneuver_time.png', 'map_feasible.png')


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (float, np.floating)):
        return None if not np.isfinite(v) else float(v)
    if isinstance(v, (np.integer, np.bool_)):
        return v.item()
    return v


def map_summary(data):
    """
    The summary of a read-back map (what ``map.json`` holds).

    Parameters
    ----------
    data : dict
        Output of `read_map`.

    Returns
    -------
    dict
        Grid, every grid array, the failures and the best points.
    """
    keys = (
        'range',
        'thrust',
        'maneuver_time',
        'cavity_clearance',
        'fin_immersion_min',
        'planing_margin',
        'config_feasible',
        'turn_feasible',
        'failed',
    )
    s = {
        'x_name': data['x_name'],
        'y_name': data['y_name'],
        'x': data['x'],
        'y': data['y'],
        'max_time': data['max_time'],
        'n_points': int(data['x'].size * data['y'].size),
        'n_failed': len(data['failures']),
        'n_config_feasible': int(data['config_feasible'].sum()),
        'n_feasible': {
            float(t): int(data['feasible'][..., k].sum()) for k, t in enumerate(data['max_time'])
        },
        'best': best_points(data),
        'failures': data['failures'],
        'grid': {k: data[k] for k in keys},
        'feasible': data['feasible'],
    }
    return _jsonable(s)


def run_map(
    case,
    grid=(21, 21),
    x_name='cavitator_diameter',
    y_name='speed',
    max_times=None,
    out_dir=None,
    quiet=False,
    procs_per_model=1,
    x_range=None,
    y_range=None,
    resume=False,
    reports=False,
    allow_large=False,
    progress=None,
):
    """
    Evaluate, record, read back and plot a design-space map of a case.

    Parameters
    ----------
    case : Case
        The case.
    grid : tuple of int
        (nx, ny).
    x_name, y_name : str
        The map variables (default d_c and V).
    max_times : sequence of float or None
        T_max limits of the feasible regions (default the case's).
    out_dir : str or Path or None
        Output directory (default ``out/<case>_map``).
    quiet : bool
        No progress lines.
    procs_per_model : int
        MPI ranks per model copy (the points are spread over ``size // procs_per_model`` copies).
    x_range, y_range : tuple or None
        Ranges of the map variables (default the case's bounds).
    resume : bool
        Continue an interrupted map in ``out_dir``: keep its recorder (renamed
        ``cases.part<k>.sql``) and evaluate only the grid points it does not hold. Refused if
        the recorder is of another case, or of another grid, map variables or T_max limits.
    reports : bool
        Write OpenMDAO's reports (`scmdao.core.recording.REPORTS`) under the output directory.
    allow_large : bool
        Allow a grid (or the case's maneuver intervals) above its soft limit
        (`scmdao.core.work`; ``--yes``): the estimate is printed before the map starts.
    progress : scmdao.core.progress.Display or None
        Where the progress goes: one status line of the map (points done, failed ones, elapsed
        time, time left) and a summary line at its end. None: a line every 5 s on stdout,
        unless ``quiet``.

    Returns
    -------
    dict or None
        The summary (on rank 0; None on the other ranks).

    Raises
    ------
    InputError
        On a bad case, grid, option or output directory, a recorder that cannot be resumed,
        or when another run holds the directory.
    RunInterrupted
        On SIGINT or SIGTERM, after the recorder is closed and ``summary.json`` written with
        ``status: "interrupted"``.
    """
    check_case(case)
    comm = world_comm()
    if not (isinstance(grid, (tuple, list)) and len(grid) == 2):
        raise MapError(f'grid = {grid!r:.80} must be a pair (nx, ny) of integers >= 2')
    nx, ny = (integer(f'grid size {a}', n, minimum=2, error=MapError) for a, n in zip('xy', grid))
    ranks = comm.size if comm is not None else 1
    check('map_points', nx * ny, f'--grid {nx}x{ny} (points)', allow_large, ranks=ranks)
    if 'intervals' in (case.maneuver or {}):
        key = 'constraints.maneuver.intervals'
        check('intervals', case.maneuver['intervals'], key, allow_large)
    xs, ys = map_grid(case, x_name, y_name, nx, ny, x_range=x_range, y_range=y_range)
    if max_times is not None:
        if isinstance(max_times, (str, bytes)) or not hasattr(max_times, '__len__'):
            raise MapError(f'--tmax {max_times!r} must be a list of times > 0 s, e.g. 5.5,4.5')
        if len(max_times) == 0:
            raise MapError('--tmax is empty; allowed: times > 0 s, e.g. 5.5,4.5')
        max_times = [number('--tmax', t, positive=True, error=MapError) for t in max_times]
    procs_per_model = integer('--procs-per-model', procs_per_model, minimum=1, error=MapError)
    if comm is not None and comm.size % procs_per_model:
        raise MapError(
            f'--procs-per-model {procs_per_model} must divide the number of MPI ranks ({comm.size})'
        )
    out = writable_dir('--out', out_dir or default_out(case.name, '_map'))
    check_outputs(out, ('cases.sql', 'summary.json', 'map.json'))
    with locked(out, comm), interruptible():
        return _map_locked(
            case,
            xs,
            ys,
            x_name,
            y_name,
            max_times,
            out,
            quiet,
            procs_per_model,
            comm,
            resume,
            reports,
            progress,
        )


def _recorded_points(out, case, xs, ys, x_name, y_name, max_times):
    """
    The sample numbers of the points recorded in ``out`` (all parts), checked against this map.

    Raises
    ------
    InputError
        If there is no recorder, or it holds another case, kind of run, grid or T_max.
    """
    rec = out / 'cases.sql'
    try:
        stems = map_recorder_stems(rec)
    except FileNotFoundError:
        raise InputError(f'--resume: no recorder file {str(rec)!r} to resume from') from None
    for stem in stems:
        if _n_recorded(stem, parts=False) == 0:
            continue  # created by a run stopped before its first point (perhaps not stamped yet)
        check_recorder(stem, '--resume', kind=('map',), case=case)
    try:
        points, _ = read_points(rec)
    except ValueError as err:
        raise InputError(f'--resume: {" ".join(str(err).split())}') from None
    nx, ny = xs.size, ys.size
    want = (
        f'allowed: the same --grid, --x, --y, --x-range, --y-range and --tmax as the '
        f'interrupted map (here {nx}x{ny}, {x_name} x {y_name})'
    )
    for k, c in sorted(points.items()):
        shape = tuple(int(v) for v in np.asarray(c['grid_shape']).ravel())
        if shape != (nx, ny):
            raise InputError(
                f'--resume: {str(rec)!r} holds a map of a {shape[0]}x{shape[1]} grid; {want}'
            )
        i, j = divmod(k, nx)
        try:
            got = (float(c[x_name][0]), float(c[y_name][0]))
            tmax = [float(t) for t in np.asarray(c['max_time']).ravel()]
        except KeyError as err:
            raise InputError(f'--resume: {str(rec)!r} records no {err}; {want}') from None
        if not (np.isclose(got[0], xs[j], rtol=1e-12) and np.isclose(got[1], ys[i], rtol=1e-12)):
            raise InputError(
                f'--resume: {str(rec)!r} holds point {k} at {x_name} = {got[0]:g}, '
                f'{y_name} = {got[1]:g}, not at {xs[j]:g}, {ys[i]:g}: another grid; {want}'
            )
        if not np.allclose(tmax, max_times, rtol=1e-12) or len(tmax) != len(max_times):
            raise InputError(
                f'--resume: {str(rec)!r} holds a map for T_max = {tmax} s, not {max_times}; {want}'
            )
    return set(points)


def _n_recorded(rec, parts=True):
    """The points recorded in every file of a map (0 for a file the run had no time to fill)."""
    from scmdao.core.recording import count_driver_cases, recorder_files

    try:
        files = map_files(rec) if parts else recorder_files(rec)
    except FileNotFoundError:
        return 0
    return sum(count_driver_cases(f) for f in files)


def _resume_command(case, out, xs, ys, x_name, y_name, max_times):
    src = case.source or f'{case.name}.toml'
    return (
        f'scmdao map {src} --grid {xs.size}x{ys.size} --x {x_name} --y {y_name} '
        f'--x-range {float(xs[0])!r},{float(xs[-1])!r} '
        f'--y-range {float(ys[0])!r},{float(ys[-1])!r} '
        f'--tmax {",".join(repr(float(t)) for t in max_times)} --out {out} --resume'
    )


def _map_locked(
    case,
    xs,
    ys,
    x_name,
    y_name,
    max_times,
    out,
    quiet,
    procs_per_model,
    comm,
    resume,
    reports,
    progress=None,
):
    rank = comm.rank if comm is not None else 0
    parallel = comm is not None
    cases_sql = out / 'cases.sql'
    max_times = map_max_times(case, max_times)
    todo, resumed, err = None, None, None
    if rank == 0:
        try:
            if resume:
                done = _recorded_points(out, case, xs, ys, x_name, y_name, max_times)
                todo = [k for k in range(xs.size * ys.size) if k not in done]
                resumed = {'n_points_recorded_before': len(done)}
                if todo:
                    # keep what is recorded: the new points go to a new cases.sql
                    resumed['file'] = keep_as_part(out)
            else:
                # a new map: the parts of an earlier, resumed one are not this map's
                for old in out.glob('cases.part*.sql*'):
                    old.unlink()
        except InputError as e:
            err = e
    if parallel:
        todo, resumed, err = comm.bcast((todo, resumed, err), root=0)
    if err is not None:
        raise err
    # everything is checked and the run owns the directory: clear the earlier run's files
    new_recording_dir(
        out, comm, clear=not resume, stale=('summary.json', 'map.json', *PLOTS, PLOTS_NOTE)
    )
    wall = 0.0
    if todo == []:  # resumed, and every point was recorded already
        if rank != 0:
            return None
        return _complete(case, out, cases_sql, wall, comm, resumed)
    n_todo = len(todo) if todo is not None else xs.size * ys.size
    task = start_task(
        progress if rank == 0 and not quiet else None,
        f'[{case.name}] map',
        'points',
        n_todo,
        exact=True,
    )
    if progress is None and not quiet:
        show = progress_printer()
    else:

        def show(done, failed, total, elapsed):
            task.update(done=done, failed=failed)

    prob = build_map_problem(
        case,
        x_name,
        xs,
        y_name,
        ys,
        max_times=max_times,
        recorder=om.SqliteRecorder(str(cases_sql), record_viewer_data=False),
        run_parallel=parallel,
        procs_per_model=procs_per_model,
        progress=None if quiet else show,
        sample_numbers=todo,
        reports=out if reports else False,
    )
    if rank == 0 and not quiet:
        ranks = comm.size if parallel else 1
        where = f'on {comm.size} MPI ranks' if parallel else 'serially'
        more = (
            f'; resumed: {resumed["n_points_recorded_before"]} recorded, {len(todo)} to go'
            if resumed is not None
            else ''
        )
        head = (
            f'{case.name}: map of {x_name} x {y_name}, {xs.size} x {ys.size} points, {where}{more}'
            f'; {estimate("map_points", len(todo or ()) or xs.size * ys.size, ranks)}'
        )
        if progress is None:
            print(head, flush=True)
        else:
            progress.print(head)
    t0 = time.perf_counter()
    interrupted = full = None
    try:
        # final_setup creates the recorder file (removing any file of that name): stamp after it
        prob.final_setup()
        stamp_recorders(out, comm, 'map', case)
        prob.run_driver()
        task.finish()
    except RunInterrupted as err:
        interrupted = err
    except Exception as err:
        if not is_disk_full(err):
            raise
        full = err  # every point recorded before is committed
    finally:
        prob.cleanup()  # closes the recorder: every point recorded so far stays readable
        task.finish('stopped')  # (nothing after the finish above)
    wall = time.perf_counter() - t0
    if full is not None and rank == 0:
        n = _n_recorded(cases_sql, parts=False)
        if n == 0:  # the disk filled while the recorder was set up: it holds nothing
            for f in out.glob('cases.sql*'):  # (the parts of a resumed map are kept)
                f.unlink()
        again = _resume_command(case, out, xs, ys, x_name, y_name, max_times)
        if n == 0 and resumed is None:
            again = again.removesuffix(' --resume')
        s = {
            'case': case.name,
            'status': 'disk_full',
            'error': reason(full),
            'n_points': int(xs.size * ys.size),
            'n_recorded_points': n,
            'resume': again,
        }
        wrote = try_write_text(out / 'summary.json', json.dumps(s, indent=2))
        raise DiskFull(
            f'disk full ({reason(full)}) in {out}: '
            + (f'the {n} points recorded are kept; ' if n else 'no point was recorded; ')
            + ('summary.json says disk_full' if wrote else 'no summary.json could be written')
            + f'; free some space, then: {s["resume"]}',
            out,
        )
    if full is not None:
        raise DiskFull(f'disk full: {reason(full)}', out)
    if interrupted is not None:
        if rank == 0:
            n = _n_recorded(cases_sql)
            s = {
                'case': case.name,
                'status': 'interrupted',
                'signal': signal.Signals(interrupted.signum).name,
                'n_points': int(xs.size * ys.size),
                'n_recorded_points': n,
                'recorder': str(cases_sql),
                'resume': _resume_command(case, out, xs, ys, x_name, y_name, max_times),
                'case_hash': case_hash(case),
                'wall_s': wall,
            }
            if resumed is not None:
                s['resumed_from'] = resumed
            try_write_text(inside(out, 'summary.json'), json.dumps(s, indent=2))
            interrupted.summary, interrupted.out_dir = s, out
        raise interrupted
    if parallel:
        comm.barrier()
    if rank != 0:
        return None
    return _complete(case, out, cases_sql, wall, comm, resumed)


def _complete(case, out, cases_sql, wall, comm, resumed):
    """Read back every recorded point (all parts), write ``map.json`` and the plots."""
    data = read_map(cases_sql)
    summary = map_summary(data)
    summary.update(
        case=case.name,
        status='complete',
        wall_s=wall,
        n_ranks=comm.size if comm is not None else 1,
        recorder_files=[Path(f).name for f in data['files']],
    )
    if resumed is not None:
        summary['resumed_from'] = resumed
    plots = write_final(
        out,
        [(inside(out, 'map.json'), json.dumps(summary, indent=1))],
        lambda: write_map_plots(cases_sql, out, data=data),
        list(PLOTS),
        f'scmdao plot {cases_sql}',
        [],
    )
    summary['plots'] = [str(p) for p in plots]
    summary['out_dir'] = str(out)
    return summary
