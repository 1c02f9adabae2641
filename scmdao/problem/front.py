"""
The range against maneuver-time-limit front: an epsilon-constraint sweep in T_max.

`run_front` runs a case with a maneuver constraint at each T_max of a list, twice:

- **tightening** (loosest limit first), each point started from the previous optimum;
- **loosening** (tightest first), each point from the previous optimum: a design that meets a
  tighter limit is a feasible start for a looser one.

At each T_max the front keeps the best feasible design of every run of both directions whose
maneuver time meets that limit (a design found for another T_max counts where it is feasible).
A T_max where no run found a feasible design is run once more with the GlobalSearch driver
(``[front] fallback``); if that fails too, the point is reported and drawn as infeasible, never
as an optimum. The slope at each point is dD*/dT_max from the KKT multipliers of the run that
found its design (`scmdao.problem.sensitivity`), zero where the limit is not active.

Writes ``OUT/front.json``, ``OUT/front.md``, ``OUT/front.png`` and one directory per run
(``OUT/<direction>/tmax_<T>``).
"""

import copy
import json

from scmdao.core.errors import InputError, writable_dir
from scmdao.core.output import save_figure, write_text_atomic
from scmdao.core.paths import check_outputs, inside
from scmdao.core.progress import start_task
from scmdao.core.work import check, check_case_work
from scmdao.drivers.restart_options import GLOBAL_OPTIONS, case_options
from scmdao.problem.case import COMMON_DRIVER_KEYS

#: The two continuation directions, in the order they run.
DIRECTIONS = ('tightening', 'loosening')


def parse_tmax(text):
    """
    The T_max values of ``LO:HI:K`` (K evenly spaced values from LO to HI, both included).

    Parameters
    ----------
    text : str
        ``LO:HI:K`` with 0 < LO < HI and an integer K >= 2.

    Returns
    -------
    list of float
        The values, ascending.

    Raises
    ------
    InputError
        If the text is not of that form, naming what is allowed.
    """
    parts = str(text).split(':')
    allowed = 'LO:HI:K with numbers 0 < LO < HI and an integer K >= 2 (e.g. 3:8:11)'
    try:
        lo, hi, k = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise InputError(f'--tmax {text!r} must be {allowed}') from None
    if not (0.0 < lo < hi) or k < 2 or hi == float('inf'):
        raise InputError(f'--tmax {text!r} must be {allowed}')
    check('front', k, f'--tmax {text} (K)', hard_only=True)  # before the list is made
    return [lo + (hi - lo) * i / (k - 1) for i in range(k)]


def _point(case, tmax, start, direction, driver=None):
    point = copy.deepcopy(case)
    point.sweep = None
    point.maneuver['max_time'] = tmax
    point.design = dict(start)
    # one problem name per run (OpenMDAO warns of a name used twice in a process)
    point.name = f'{case.name}_tmax_{tmax:g}_{direction}'
    if driver is not None:
        point.driver = driver
    return point


def _row(tmax, direction, s, out):
    ok = bool(s.get('success'))
    perf = s.get('performance') or {}
    sens = s.get('sensitivities') or {}
    return {
        'max_time_s': tmax,
        'direction': direction,
        'success': ok,
        'range_m': perf.get('range_m') if ok else None,
        'maneuver_time_s': perf.get('maneuver_time_s') if ok else None,
        'dD_dTmax_m_per_s': sens.get('dD_dTmax_m_per_s') if ok else None,
        'kkt_residual': sens.get('kkt_residual') if ok else None,
        'design': s.get('design') if ok else None,
        'out': str(out),
    }


def run_front(
    case,
    out_dir,
    tmax_values,
    quiet=False,
    run=None,
    fallback=True,
    allow_large=False,
    progress=None,
):
    """
    Run the T_max front of a case.

    Parameters
    ----------
    case : Case
        A case with a maneuver constraint (its own ``max_time`` is replaced at each point).
    out_dir : str or Path
        Output directory.
    tmax_values : sequence of float
        The limits, in any order (s).
    quiet : bool
        No progress lines.
    run : callable or None
        ``run(case, out_dir, quiet)`` -> summary of one optimization (default
        `scmdao.problem.study.run_study`, with no N2 diagram).
    fallback : bool
        Run the GlobalSearch driver at a T_max that no continuation run met.
    allow_large : bool
        Allow more T_max values (or sizes of the case) than their soft limits
        (`scmdao.core.work`; ``--yes``).
    progress : scmdao.core.progress.Display or None
        The progress display: a status line of the front (runs done, infeasible ones, time
        left) above that of the running study's stage (`run_study`, for the default ``run``).

    Returns
    -------
    list of dict
        One row per T_max, ascending: ``max_time_s``, ``success``, ``range_m``,
        ``maneuver_time_s``, ``dD_dTmax_m_per_s``, ``design``, ``found_by`` (the run:
        direction and T_max) and ``status``.
    """
    if case.maneuver is None:
        raise InputError(f'case {case.name!r} has no maneuver constraint: a front needs one')
    values = sorted({float(t) for t in tmax_values})
    if len(values) < 2:
        raise InputError(f'tmax_values {list(tmax_values)!r} must hold at least 2 values')
    check('front', len(values), '--tmax (K)', allow_large)
    check_case_work(case, allow_large)
    out = check_outputs(writable_dir('--out', out_dir), ('front.json', 'front.md', 'front.png'))
    if run is None:
        from scmdao.problem.study import run_study

        def run(point, sub, quiet):
            return run_study(
                point, sub, quiet, None, kind='sweep', allow_large=True, progress=progress
            )

    # the fallback runs, if any, are added to the total when they are known
    task = start_task(
        None if quiet else progress,
        f'[{case.name}] front',
        'runs',
        len(DIRECTIONS) * len(values),
        exact=True,
        failed_label='infeasible',
    )
    runs = []
    for direction in DIRECTIONS:
        order = values[::-1] if direction == 'tightening' else values
        start = dict(case.design)
        for tmax in order:
            sub = inside(out, direction, f'tmax_{tmax:g}')
            s = run(_point(case, tmax, start, direction), sub, quiet)
            row = _row(tmax, direction, s, sub)
            runs.append(row)
            task.update(done=len(runs), failed=task.failed + (not row['success']))
            if row['success']:
                start.update(row['design'])
    rows = _best(values, runs)
    if fallback:
        task.total = len(runs) + sum(not r['success'] for r in rows)
        for r in rows:
            if r['success']:
                continue
            # GlobalSearch's defaults where the case's driver table does not set the key; of
            # that table only what GlobalSearch takes (a RandomRestart table's radius is not)
            kept = {
                k: v
                for k, v in case.driver.items()
                if k in GLOBAL_OPTIONS or k in COMMON_DRIVER_KEYS
            }
            driver = {**case_options({}, options=GLOBAL_OPTIONS), **kept}
            driver['name'] = 'GlobalSearch'
            sub = inside(out, 'global', f'tmax_{r["max_time_s"]:g}')
            s = run(_point(case, r['max_time_s'], case.design, 'global', driver), sub, quiet)
            runs.append(_row(r['max_time_s'], 'global', s, sub))
            task.update(done=len(runs), failed=task.failed + (not runs[-1]['success']))
        rows = _best(values, runs)
    task.finish()
    write_text_atomic(
        inside(out, 'front.json'), json.dumps({'front': rows, 'runs': runs}, indent=2)
    )
    write_text_atomic(inside(out, 'front.md'), front_markdown(case.name, rows))
    plot_front(rows, out / 'front.png', title=f'{case.name}: range against T_max')
    return rows


def _best(values, runs):
    """The best feasible design for each T_max over every run whose T meets it."""
    rows = []
    for tmax in values:
        meets = [
            q
            for q in runs
            if q['success']
            and q['maneuver_time_s'] is not None
            and q['maneuver_time_s'] <= tmax + 1e-6
        ]
        if not meets:
            rows.append(
                {
                    'max_time_s': tmax,
                    'success': False,
                    'status': 'infeasible: no run found a design that meets every constraint',
                    'range_m': None,
                    'maneuver_time_s': None,
                    'dD_dTmax_m_per_s': None,
                    'design': None,
                    'found_by': None,
                }
            )
            continue
        # the best range; among equal ones (to 1e-6 m) the run at this very limit
        b = max(meets, key=lambda q: (round(q['range_m'], 6), q['max_time_s'] == tmax))
        own = b['max_time_s'] == tmax
        rows.append(
            {
                'max_time_s': tmax,
                'success': True,
                'status': 'optimum'
                if own
                else f'best design of the run at T_max = {b["max_time_s"]:g} s ({b["direction"]})',
                'range_m': b['range_m'],
                'maneuver_time_s': b['maneuver_time_s'],
                # the slope of the run at this T_max; a design found for another limit, where
                # it is inside this one's, has T_max inactive
                'dD_dTmax_m_per_s': b['dD_dTmax_m_per_s'] if own else 0.0,
                'design': b['design'],
                'found_by': {'direction': b['direction'], 'max_time_s': b['max_time_s']},
            }
        )
    return rows


def front_markdown(name, rows):
    """The front as a Markdown table."""
    lines = [
        f'# {name}: optimal range against the maneuver time limit',
        '',
        '| T_max (s) | result | range D (m) | T_mocp (s) | dD*/dT_max (m/s) | found by |',
        '|---:|---|---:|---:|---:|---|',
    ]
    for r in rows:
        if not r['success']:
            lines.append(f'| {r["max_time_s"]:g} | **infeasible** | | | | |')
            continue
        f = r['found_by']
        slope = r['dD_dTmax_m_per_s']
        lines.append(
            f'| {r["max_time_s"]:g} | {r["status"]} | {r["range_m"]:.1f} | '
            f'{r["maneuver_time_s"]:.3f} | {"" if slope is None else f"{slope:.4g}"} | '
            f'{f["direction"]}, T_max = {f["max_time_s"]:g} s |'
        )
    return '\n'.join(lines) + '\n'


def plot_front(rows, path, title=''):
    """
    Range against T_max, with the multiplier slope drawn at each point and the infeasible marked.

    Parameters
    ----------
    rows : list of dict
        `run_front`'s rows.
    path : str or Path
        The PNG to write.
    title : str
        Figure title.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from scmdao.problem.plots import mark_on_axis

    ok = [r for r in rows if r['success']]
    bad = [r for r in rows if not r['success']]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    if ok:
        t = [r['max_time_s'] for r in ok]
        d = [r['range_m'] for r in ok]
        ax.plot(t, d, 'o-', color='C0', label='best feasible design')
        span = 0.25 * (max(r['max_time_s'] for r in rows) - min(r['max_time_s'] for r in rows))
        span /= max(len(rows) - 1, 1)
        for r in ok:
            s = r['dD_dTmax_m_per_s']
            if s is None:
                continue
            x0, y0 = r['max_time_s'], r['range_m']
            ax.plot([x0 - span, x0 + span], [y0 - s * span, y0 + s * span], '-', color='C3', lw=2)
        ax.plot([], [], '-', color='C3', lw=2, label='slope dD*/dT_max (KKT multiplier)')
    if bad:
        # on the axis, not at a range: an infeasible limit has no optimum to draw
        mark_on_axis(
            ax,
            [r['max_time_s'] for r in bad],
            label='no feasible design found (no optimum)',
            color='k',
            height=0.04,
            ms=10,
            mew=2,
            zorder=None,
        )
    ax.set_xlabel('maneuver time limit T_max (s)')
    ax.set_ylabel('optimal range D* (m)')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc='lower right')
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
