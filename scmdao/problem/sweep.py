"""
A sweep: one study per maximum maneuver time of a case's ``[sweep]``, tightest first.

`run_sweep` runs each point with `run_study` (into ``OUT/tmax_<T>/``) from the previous optimum
(a continuation in T_max), reports for each T_max the best feasible design of the whole sweep
(`best_of_sweep`), and writes ``OUT/sweep.json`` and ``OUT/sweep.md`` (`sweep_markdown`).
"""

import json
import signal

from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.core.errors import InputError, writable_dir
from scmdao.core.interrupt import RunInterrupted, interruptible
from scmdao.core.output import try_write_text, write_text_atomic
from scmdao.core.parallel import world_comm
from scmdao.core.paths import inside
from scmdao.core.progress import start_task
from scmdao.core.rundir import locked
from scmdao.core.work import check_case_work
from scmdao.problem.builder import build_problem
from scmdao.problem.case import check_case
from scmdao.problem.front import case_at_limit
from scmdao.problem.n2 import write_n2
from scmdao.problem.report import fmt
from scmdao.problem.runner import run_study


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
        point = case_at_limit(case, tmax, start, f'{case.name}_tmax_{tmax:g}')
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
    best_of_sweep(rows)
    task.finish()
    order = {t: i for i, t in enumerate(case.sweep)}
    rows.sort(key=lambda q: order[q['max_time_s']])
    if rank != 0:
        return rows
    write_text_atomic(inside(out, 'sweep.json'), json.dumps(rows, indent=2))
    write_text_atomic(inside(out, 'sweep.md'), sweep_markdown(case.name, rows))
    return rows


def best_of_sweep(rows):
    """
    Report for each T_max the best feasible design of the sweep (in place).

    A design that meets a tighter limit meets every looser one: a row whose own run found a
    shorter range, or nothing feasible, takes the best design found at a tighter limit, and its
    status says which run found it (the local optimizer may not).

    Parameters
    ----------
    rows : list of dict
        One row per T_max (`run_sweep`), as each point's run ended.
    """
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


def sweep_markdown(name, rows):
    """
    The sweep as a Markdown table (the text of ``sweep.md``).

    Parameters
    ----------
    name : str
        The case's name.
    rows : list of dict
        Output of `run_sweep`.

    Returns
    -------
    str
        The table.
    """
    lines = [
        f'# {name}: optimal range against the maneuver time limit',
        '',
        '| T_max (s) | result | range D (m) | T_mocp (s) | d_c (m) | V (m/s) |',
        '|---:|---|---:|---:|---:|---:|',
    ]
    for r in rows:
        d = r['design'] or {}
        lines.append(
            f'| {r["max_time_s"]:g} | {r["status"] if r["success"] else "**infeasible**"} | '
            f'{fmt(r["range_m"], ".1f")} | {fmt(r["maneuver_time_s"], ".3f")} | '
            f'{fmt(d.get("cavitator_diameter"), ".4f")} | {fmt(d.get("speed"), ".2f")} |'
        )
    return '\n'.join(lines) + '\n'
