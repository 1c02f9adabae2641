"""
The range against maneuver-time-limit front, refined where the optimal range changes.

An epsilon-constraint sweep in T_max.

`run_front` runs a case with a maneuver constraint at each T_max of a list, twice:

- **tightening** (loosest limit first), each point started from the previous optimum;
- **loosening** (tightest first), each point from the previous optimum: a design that meets a
  tighter limit is a feasible start for a looser one.

At each T_max the front keeps the best feasible design of every run of both directions whose
maneuver time meets that limit (a design found for another T_max counts where it is feasible).

**Refinement** (``refine`` added limits at most, counted before anything runs): the front then
bisects, widest interval first,

- the **knee**: two neighbouring limits whose optimal ranges differ by more than ``range_tol``
  and are more than ``knee_width`` apart;
- the **infeasible bracket**: the largest limit where no design was found and the smallest
  where one was, while they are more than ``bracket_width`` apart.

A new limit is run from both neighbours' designs: the looser one's (tightening) and, where it
has one, the tighter one's (loosening; a feasible start, since its design meets the new limit).

**Fallback** (``[front] fallback``, on by default): at the edge of the infeasible bracket (the
largest T_max where no run found a design below the smallest where one did), the GlobalSearch
driver runs once. If it finds a design the bracket moves and the refinement goes on; if not, the
edge and every tighter limit are reported and drawn as infeasible, never as an optimum. The
feasible sets are nested (a design that meets a tighter limit meets every looser one), so a
global search below an edge where one found nothing is not run.

The slope at each point is dD*/dT_max from the KKT multipliers of the run that found its design
(`scmdao.problem.sensitivity`), zero where the limit is not active; `front_report.slope_checks`
compares it with the secants to the neighbouring points.

Writes ``OUT/front.json``, ``OUT/front.md``, ``OUT/front.png`` and one directory per run
(``OUT/<direction>/tmax_<T>``).
"""

import copy
import json

from scmdao.core.errors import InputError, integer, number, writable_dir
from scmdao.core.output import write_text_atomic
from scmdao.core.paths import check_outputs, inside
from scmdao.core.progress import start_task
from scmdao.core.work import check, check_case_work
from scmdao.drivers.restart_options import GLOBAL_OPTIONS, case_options
from scmdao.problem.case import COMMON_DRIVER_KEYS
from scmdao.problem.front_report import bracket, front_markdown, plot_front, slope_checks

#: The two continuation directions, in the order they run.
DIRECTIONS = ('tightening', 'loosening')

#: Refinement defaults: added limits, range tolerance (m), knee and bracket widths (s).
REFINE = 8
RANGE_TOL = 1.0
KNEE_WIDTH = 0.05
BRACKET_WIDTH = 0.1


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


def case_at_limit(case, tmax, start, name, driver=None):
    """
    The case of one point of a sweep or a front: its maneuver limit ``tmax``, started at ``start``.

    Parameters
    ----------
    case : Case
        The case with a maneuver constraint (not changed).
    tmax : float
        The point's T_max (s).
    start : Mapping
        Its starting design.
    name : str
        Its problem name (one per run: OpenMDAO warns of a name used twice in a process).
    driver : dict or None
        A driver table in place of the case's.

    Returns
    -------
    Case
        A copy without a sweep.
    """
    point = copy.deepcopy(case)
    point.sweep = None
    point.maneuver['max_time'] = tmax
    point.design = dict(start)
    point.name = name
    if driver is not None:
        point.driver = driver
    return point


def _point(case, tmax, start, direction, driver=None):
    return case_at_limit(case, tmax, start, f'{case.name}_tmax_{tmax:g}_{direction}', driver)


def _row(tmax, direction, s, out):
    ok = bool(s.get('success'))
    perf = s.get('performance') or {}
    sens = s.get('sensitivities') or {}
    # the inequality constraints and design bounds at the optimum (the trims' equality
    # residuals, always at their value, are left out)
    active = [a for a in sens.get('active') or [] if not a.endswith('_residual')]
    active += [f'{b} (bound)' for b in s.get('active_bounds') or []]
    return {
        'max_time_s': tmax,
        'direction': direction,
        'success': ok,
        'range_m': perf.get('range_m') if ok else None,
        'maneuver_time_s': perf.get('maneuver_time_s') if ok else None,
        'dD_dTmax_m_per_s': sens.get('dD_dTmax_m_per_s') if ok else None,
        'kkt_residual': sens.get('kkt_residual') if ok else None,
        'active': active if ok else None,
        'design': s.get('design') if ok else None,
        'out': str(out),
    }


def _global_driver(case):
    """GlobalSearch's options, with the case's driver keys that GlobalSearch takes."""
    # a RandomRestart table's radius is not one of them
    kept = {k: v for k, v in case.driver.items() if k in GLOBAL_OPTIONS or k in COMMON_DRIVER_KEYS}
    driver = {**case_options({}, options=GLOBAL_OPTIONS), **kept}
    driver['name'] = 'GlobalSearch'
    return driver


def run_front(
    case,
    out_dir,
    tmax_values,
    quiet=False,
    run=None,
    fallback=True,
    allow_large=False,
    progress=None,
    refine=REFINE,
    range_tol=RANGE_TOL,
    knee_width=KNEE_WIDTH,
    bracket_width=BRACKET_WIDTH,
):
    """
    Run the T_max front of a case, refined at its knee and at the edge of what is feasible.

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
        Run the GlobalSearch driver at the edge of the infeasible bracket.
    allow_large : bool
        Allow more T_max values (or sizes of the case) than their soft limits
        (`scmdao.core.work`; ``--yes``).
    progress : scmdao.core.progress.Display or None
        The progress display: a status line of the front (runs done, infeasible ones, time
        left) above that of the running study's stage (`run_study`, for the default ``run``).
    refine : int
        At most this many limits added by bisection (0: the listed limits only).
    range_tol : float
        Neighbouring optimal ranges that differ by more than this (m) are bisected.
    knee_width : float
        ... while the limits are more than this far apart (s).
    bracket_width : float
        The infeasible bracket is bisected while wider than this (s).

    Returns
    -------
    list of dict
        One row per T_max, ascending: ``max_time_s``, ``success``, ``range_m``,
        ``maneuver_time_s``, ``dD_dTmax_m_per_s``, ``active``, ``design``, ``found_by`` (the
        run: direction and T_max), ``status``, ``added`` (a limit of the refinement) and
        ``slope_check`` (`front_report.slope_checks`).
    """
    if case.maneuver is None:
        raise InputError(f'case {case.name!r} has no maneuver constraint: a front needs one')
    values = sorted({float(t) for t in tmax_values})
    if len(values) < 2:
        raise InputError(f'tmax_values {list(tmax_values)!r} must hold at least 2 values')
    refine = integer('refine', refine, minimum=0)
    range_tol = number('range_tol', range_tol, positive=True)
    knee_width = number('knee_width', knee_width, positive=True)
    bracket_width = number('bracket_width', bracket_width, positive=True)
    # the listed and the added limits, each run twice (and once more at most by the fallback)
    check('front', len(values) + refine, '--tmax (K) + --refine', allow_large)
    check_case_work(case, allow_large)
    out = check_outputs(writable_dir('--out', out_dir), ('front.json', 'front.md', 'front.png'))
    if run is None:
        from scmdao.problem.study import run_study

        def run(point, sub, quiet):
            return run_study(
                point, sub, quiet, None, kind='sweep', allow_large=True, progress=progress
            )

    listed = list(values)
    # the added and fallback runs are added to the total when they are known
    task = start_task(
        None if quiet else progress,
        f'[{case.name}] front',
        'runs',
        len(DIRECTIONS) * len(values),
        exact=True,
        failed_label='infeasible',
    )
    runs = []

    def one(tmax, start, direction, driver=None):
        sub = inside(out, direction, f'tmax_{tmax:g}')
        s = run(_point(case, tmax, start, direction, driver), sub, quiet)
        runs.append(_row(tmax, direction, s, sub))
        task.update(done=len(runs), failed=task.failed + (not runs[-1]['success']))
        return runs[-1]

    for direction in DIRECTIONS:
        order = values[::-1] if direction == 'tightening' else values
        start = dict(case.design)
        for tmax in order:
            row = one(tmax, start, direction)
            if row['success']:
                start.update(row['design'])
    # the bracket first (bisection, then GlobalSearch at its edge, again while that finds a
    # design), then the knee, widest interval first
    tried, added, edge_done = set(), 0, False
    widths = (range_tol, knee_width, bracket_width)
    while True:
        rows = _best(values, runs)
        bracket, knee = _splits(rows, *widths) if added < refine else (None, None)
        split = bracket
        if split is None and not edge_done:
            edge = _edge(rows)
            if fallback and edge is not None and edge not in tried:
                tried.add(edge)
                task.total = (task.total or 0) + 1
                found = one(edge, case.design, 'global', _global_driver(case))['success']
                edge_done = not found
                continue
            edge_done = True
        split = split or knee
        if split is None:
            break
        lower, upper = split
        tmax = round(0.5 * (lower['max_time_s'] + upper['max_time_s']), 9)
        starts = [('tightening', upper)] + [('loosening', lower)] * lower['success']
        task.total = (task.total or 0) + len(starts)
        for direction, neighbour in starts:
            one(tmax, {**case.design, **neighbour['design']}, direction)
        values = sorted({*values, tmax})
        added += 1
    rows = _best(values, runs, tried)
    for r in rows:
        r['added'] = r['max_time_s'] not in listed
    for r, c in zip(rows, slope_checks(rows), strict=True):
        r['slope_check'] = c
    task.finish()
    write_text_atomic(
        inside(out, 'front.json'), json.dumps({'front': rows, 'runs': runs}, indent=2)
    )
    write_text_atomic(inside(out, 'front.md'), front_markdown(case.name, rows))
    plot_front(rows, out / 'front.png', title=f'{case.name}: range against T_max')
    return rows


def _splits(rows, range_tol, knee_width, bracket_width):
    """
    The neighbouring rows to bisect next: (the infeasible bracket, the widest knee interval).

    Either is None where nothing asks for it.
    """
    bracket, knee = None, None
    for a, b in zip(rows, rows[1:], strict=False):
        width = b['max_time_s'] - a['max_time_s']
        if not b['success']:
            continue
        if not a['success']:
            if width > bracket_width:
                bracket = (a, b)
        elif abs(b['range_m'] - a['range_m']) > range_tol and width > knee_width:
            if knee is None or width > knee[1]['max_time_s'] - knee[0]['max_time_s'] + 1e-12:
                knee = (a, b)
    return bracket, knee


def _edge(rows):
    """The largest infeasible T_max below the smallest feasible one (the largest if none is)."""
    return bracket(rows)[0]


def _best(values, runs, searched=()):
    """The best feasible design for each T_max over every run whose T meets it."""
    rows = []
    searched = sorted(searched)
    for tmax in values:
        meets = [
            q
            for q in runs
            if q['success']
            and q['maneuver_time_s'] is not None
            and q['maneuver_time_s'] <= tmax + 1e-6
        ]
        if not meets:
            status = 'infeasible: no run found a design that meets every constraint'
            above = [t for t in searched if t >= tmax]
            if above:
                status += (
                    f' (GlobalSearch found none at T_max = {above[0]:g} s'
                    + ('' if above[0] == tmax else ', a looser limit')
                    + ')'
                )
            rows.append(
                {
                    'max_time_s': tmax,
                    'success': False,
                    'status': status,
                    'range_m': None,
                    'maneuver_time_s': None,
                    'dD_dTmax_m_per_s': None,
                    'active': None,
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
                'active': b.get('active'),
                'design': b['design'],
                'found_by': {'direction': b['direction'], 'max_time_s': b['max_time_s']},
            }
        )
    return rows
