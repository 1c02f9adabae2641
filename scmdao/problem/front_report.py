"""
The front's report: slope checks, the Markdown table and the figure.

The multiplier slopes are checked against the secants; everything here reads the rows of
`scmdao.problem.front` and draws them.
"""

import textwrap

from scmdao.core.output import save_figure

#: A multiplier agrees with the secants when it lies between them, widened by this (m/s) ...
SLOPE_ABS_TOL = 1.0
#: ... plus this fraction of the largest of the slope and the secants.
SLOPE_REL_TOL = 0.1
#: A maneuver time within this of its limit (s) counts as at the limit.
AT_LIMIT = 1e-3


def _secant(a, b):
    return (b['range_m'] - a['range_m']) / (b['max_time_s'] - a['max_time_s'])


def slope_checks(rows):
    """
    Each point's multiplier slope dD*/dT_max against the secants to its feasible neighbours.

    The optimal range of a front is nondecreasing in T_max; where it is concave between the
    neighbours, its slope at a point lies between the secant to the tighter neighbour (the
    larger) and that to the looser one (where it is convex, the other way round). The check
    says ``agrees`` when the multiplier lies between the two secants, or at an end of the front
    on the side of its one secant that concavity gives (at most the tighter neighbour's, at
    least the looser one's), widened by `SLOPE_ABS_TOL` + `SLOPE_REL_TOL` times the largest
    slope, and otherwise why not.

    Parameters
    ----------
    rows : list of dict
        `run_front`'s rows, ascending in ``max_time_s``.

    Returns
    -------
    list of dict or None
        Per row (None where it is infeasible): ``secants`` (tighter, looser; None where that
        neighbour is missing or infeasible, m/s), ``agrees`` (bool or None when there is
        nothing to compare) and ``reason``.
    """
    checks = []
    for i, r in enumerate(rows):
        if not r['success']:
            checks.append(None)
            continue
        near = []
        for j in (i - 1, i + 1):
            q = rows[j] if 0 <= j < len(rows) else None
            near.append(
                None
                if q is None or not q['success']
                else _secant(*sorted((q, r), key=lambda x: x['max_time_s']))
            )
        known = [s for s in near if s is not None]
        slope = r['dD_dTmax_m_per_s']
        check = {'secants': near, 'agrees': None, 'reason': ''}
        checks.append(check)
        if slope is None:
            check['reason'] = 'no multiplier: the run reported no sensitivity'
            continue
        if not known:
            check['reason'] = 'no feasible neighbour to compare with'
            continue
        tol = SLOPE_ABS_TOL + SLOPE_REL_TOL * max(abs(slope), *map(abs, known))
        if len(known) == 2:
            check['agrees'] = min(known) - tol <= slope <= max(known) + tol
        elif near[0] is not None:  # the tighter neighbour only: D* rises at most that steeply
            check['agrees'] = slope <= near[0] + tol
        else:  # the looser neighbour only: at least that steeply
            check['agrees'] = slope >= near[1] - tol
        if check['agrees']:
            check['reason'] = 'the multiplier lies between the secants'
            continue
        at_limit = r['maneuver_time_s'] >= r['max_time_s'] - AT_LIMIT
        if at_limit and abs(slope) <= tol:
            check['reason'] = (
                f'the limit is met to {r["max_time_s"] - r["maneuver_time_s"]:.1e} s with a zero '
                'multiplier: active but degenerate (strict complementarity fails), so the '
                'multiplier is a one-sided slope; the secants are the better estimate'
            )
        elif not at_limit and abs(slope) <= tol:
            check['reason'] = (
                f'the limit is inactive here (T_mocp {r["maneuver_time_s"]:.3f} s), yet a '
                'neighbour differs: the neighbours are other local optima (found by other '
                'runs), so the front is not concave there'
            )
        else:
            check['reason'] = (
                "the multiplier is the slope of this run's local optimum; its neighbours are "
                'other local optima, so the secants between them are not its slope'
            )
    return checks


def _fmt(x, spec):
    return '' if x is None else format(x, spec)


def front_markdown(name, rows):
    """The front as a Markdown table, with its bracket and the slope checks."""
    lines = [
        f'# {name}: optimal range against the maneuver time limit',
        '',
        '| T_max (s) | result | range D (m) | T_mocp (s) | dD*/dT_max (m/s) | secants (m/s) '
        '| slope check | active constraints | found by |',
        '|---:|---|---:|---:|---:|---|---|---|---|',
    ]
    for r in rows:
        t = f'{r["max_time_s"]:g}' + (' (added)' if r.get('added') else '')
        if not r['success']:
            lines.append(f'| {t} | **infeasible** | | | | | | | {r["status"]} |')
            continue
        f = r['found_by']
        c = r.get('slope_check') or {}
        secants = ', '.join(_fmt(s, '.4g') or '-' for s in c.get('secants') or [])
        verdict = {True: 'agrees', False: 'differs: ' + c.get('reason', ''), None: ''}
        lines.append(
            f'| {t} | {r["status"]} | {r["range_m"]:.2f} | {r["maneuver_time_s"]:.4f} | '
            f'{_fmt(r["dD_dTmax_m_per_s"], ".4g")} | {secants} | '
            f'{verdict[c.get("agrees")] or c.get("reason", "")} | '
            f'{", ".join(r.get("active") or []) or "none"} | '
            f'{f["direction"]}, T_max = {f["max_time_s"]:g} s |'
        )
    lo, hi = bracket(rows)
    lines.append('')
    if hi is None:
        lines.append('No limit of the front has a feasible design.')
    elif lo is None:
        lines.append(f'Every limit has a feasible design (the tightest, {hi:g} s).')
    else:
        lines.append(
            f'Infeasible bracket: no design was found at T_max = {lo:g} s and below; one was '
            f'at {hi:g} s ({hi - lo:.3g} s wide).'
        )
    return '\n'.join(lines) + '\n'


def bracket(rows):
    """(largest infeasible T_max below every feasible one, smallest feasible T_max)."""
    good = [r['max_time_s'] for r in rows if r['success']]
    hi = min(good) if good else None
    bad = [
        r['max_time_s'] for r in rows if not r['success'] and (hi is None or r['max_time_s'] < hi)
    ]
    return (max(bad) if bad else None), hi


def _short(name):
    return name.replace('level_trim.', 'level ').replace('turn_trim.', 'turn ')


def plot_front(rows, path, title=''):
    """
    The front in two panels: D* against T_max with the multiplier slopes, and T_mocp.

    Points whose maneuver limit is active are red, the others blue; added limits (the
    refinement's) are open. Each point is labelled with the constraints active there beyond
    those active at every point (named in the legend's title). Infeasible limits are a hatched
    band, the bracket between them and the first feasible one a grey band; the lower panel draws
    T_mocp with the line T_mocp = T_max.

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
    fig, (ax, bx) = plt.subplots(
        2, 1, figsize=(8.0, 7.0), sharex=True, gridspec_kw={'height_ratios': [3, 2]}
    )
    tmin, tmax = rows[0]['max_time_s'], rows[-1]['max_time_s']
    pad = 0.03 * (tmax - tmin)
    lo, hi = bracket(rows)
    for a in (ax, bx):
        if lo is not None:
            a.axvspan(tmin - pad, lo, color='0.5', alpha=0.25, hatch='//', lw=0)
            if hi is not None:
                a.axvspan(lo, hi, color='0.8', alpha=0.35, lw=0)
        a.grid(True, alpha=0.3)
        a.set_xlim(tmin - pad, tmax + pad)
    if lo is not None:
        ax.fill_between([], [], color='0.5', alpha=0.25, hatch='//', label='no design found')
        if hi is not None:
            ax.fill_between(
                [], [], color='0.8', alpha=0.35, label=f'bracket ({hi - lo:.3g} s wide)'
            )
    common = set.intersection(*(set(r.get('active') or []) for r in ok)) if ok else set()
    if ok:
        t = [r['max_time_s'] for r in ok]
        ax.plot(t, [r['range_m'] for r in ok], '-', color='0.4', lw=1, zorder=1)
        bx.plot(t, [r['maneuver_time_s'] for r in ok], '-', color='0.4', lw=1, zorder=1)
        d_span = max(r['range_m'] for r in ok) - min(r['range_m'] for r in ok)
        span = 0.25 * (tmax - tmin) / max(len(rows) - 1, 1)
        for r in ok:
            x0, y0 = r['max_time_s'], r['range_m']
            active = r['maneuver_time_s'] >= x0 - AT_LIMIT
            style = {
                'color': 'C3' if active else 'C0',
                'mfc': 'none' if r.get('added') else ('C3' if active else 'C0'),
                'ms': 7,
                'zorder': 3,
            }
            ax.plot([x0], [y0], 'o', **style)
            bx.plot([x0], [r['maneuver_time_s']], 'o', **style)
            s = r['dD_dTmax_m_per_s']
            if s is not None:
                ax.plot([x0 - span, x0 + span], [y0 - s * span, y0 + s * span], '-', color='C2')
            extra = sorted(set(r.get('active') or []) - common)
            if extra and len(ok) <= 25:
                ax.annotate(
                    '\n'.join(_short(e) for e in extra),
                    (x0, y0),
                    xytext=(4, -4 - 0.02 * d_span),
                    textcoords='offset points',
                    fontsize=6,
                    va='top',
                    color='0.3',
                )
    bad = [r['max_time_s'] for r in rows if not r['success']]
    if bad:
        # on the axis, not at a range: an infeasible limit has no optimum to draw
        mark_on_axis(ax, bad, label='limit run, no design found', color='k', height=0.03)
    ax.plot([], [], 'o', color='C3', label='maneuver limit active')
    ax.plot([], [], 'o', color='C0', label='maneuver limit inactive')
    ax.plot([], [], 'o', color='k', mfc='none', label='added by the refinement')
    ax.plot([], [], '-', color='C2', label='slope dD*/dT_max (KKT multiplier)')
    bx.plot([tmin, tmax], [tmin, tmax], '--', color='k', lw=1, label='T_mocp = T_max')
    ax.set_ylabel('optimal range D* (m)')
    bx.set_ylabel('maneuver time T_mocp (s)')
    bx.set_xlabel('maneuver time limit T_max (s)')
    ax.set_title(title)
    names = ', '.join(sorted(_short(c) for c in common)) or 'none'
    heading = textwrap.fill('active at every point: ' + names, 48)
    leg = ax.legend(loc='lower right', fontsize=7, title=heading)
    leg.get_title().set_fontsize(6)
    bx.legend(loc='upper left', fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
