"""
The three map plots, made from a map's recorder file(s) alone (`scmdao.maps.reader.read_map`).

- ``map_range.png``: range of fin-supported level flight with the boundary of each
  configurational constraint of the registry (the reference's Fig. 5);
- ``map_maneuver_time.png``: the minimum maneuver time T_mocp (Fig. 7);
- ``map_feasible.png``: the feasible regions for each T_max, with the unconstrained optimum
  and the best feasible point of each limit marked (Fig. 8).

Failed points are drawn on every plot, with the analysis that failed.
"""

import itertools
from pathlib import Path

import numpy as np

from scmdao.config import registry
from scmdao.core.output import save_figure
from scmdao.maps.reader import best_point, best_points, read_map

_FAIL_MARKERS = {
    'level trim failed': ('x', 'k', 'no level trim within the control limits'),
    'maneuver failed': ('+', 'crimson', 'maneuver NLP failed'),
    'turn trim failed': ('1', 'darkorange', 'no turn trim within the control limits'),
    'analysis failed': ('x', 'grey', 'analysis failed'),
}
#: The colours of the constraint boundaries, in `map_constraints` order (S22, S23, S25, then
#: any constraint added to the registry).
_BOUNDARY_COLORS = ('red', 'orange', 'magenta', 'cyan', 'saddlebrown', 'olive', 'navy')
_LABELS = {
    'cavitator_diameter': ('cavitator diameter d_c (mm)', 1000.0),
    'speed': ('speed V (m/s)', 1.0),
    'fin_span': ('fin span L_fin (mm)', 1000.0),
    'fin_root_x': ('fin station x_fin (m)', 1.0),
    'radius': ('fuselage radius R_veh (mm)', 1000.0),
    'length': ('length L_veh (m)', 1.0),
    'cone_length': ('cone length L_cone (m)', 1.0),
    'aft_length': ('afterbody length L_aft (mm)', 1000.0),
}


def _pyplot():
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def _axes(data):
    xl, xs = _LABELS.get(data['x_name'], (data['x_name'], 1.0))
    yl, ys = _LABELS.get(data['y_name'], (data['y_name'], 1.0))
    return data['x'] * xs, data['y'] * ys, xl, yl, xs, ys


def _boundaries(ax, data, X, Y):
    """The boundary of each configurational constraint on the vehicle and at the level trim."""
    drawn = [
        c for c in data['constraints'] if c.configurational and c.condition != registry.TURN_TRIM
    ]
    for con, color in zip(drawn, itertools.cycle(_BOUNDARY_COLORS)):
        f, b = data[con.key], con.bound
        label = con.quantity.boundary or f'{con.quantity.name} = {b:g}'
        if np.isfinite(f).sum() > 3 and np.nanmin(f) < b < np.nanmax(f):
            ax.contour(X, Y, np.ma.masked_invalid(f), levels=[b], colors=color, linewidths=2)
            ax.plot([], [], color=color, lw=2, label=label)


def _failures(ax, data, X, Y, kinds=None):
    gx, gy = np.meshgrid(X, Y)
    for kind in _FAIL_MARKERS if kinds is None else kinds:
        pts = [(f['i'], f['j']) for f in data['failures'] if f['kind'] == kind]
        if pts:
            i, j = np.array(pts).T
            m, c, text = _FAIL_MARKERS[kind]
            ax.plot(
                gx[i, j],
                gy[i, j],
                m,
                color=c,
                ms=6,
                mew=1.2,
                ls='none',
                label=f'failed: {text} ({len(pts)})',
            )


def _finish(fig, ax, xl, yl, title, path):
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(title, fontsize=10)
    ax.legend(loc='upper right', fontsize=7, framealpha=0.85)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def plot_range_map(data, path=None):
    """
    Range of level flight over the map, with the configurational boundaries and failed points.

    Parameters
    ----------
    data : dict
        Output of `read_map`.
    path : str or Path or None
        PNG file to write.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    plt = _pyplot()
    X, Y, xl, yl, xs, ys = _axes(data)
    fig, ax = plt.subplots(figsize=(7.5, 5.8))
    rng = np.ma.masked_invalid(data['range'])
    cs = ax.contourf(X, Y, rng, levels=20, cmap='viridis')
    ax.contour(X, Y, rng, levels=cs.levels[::4], colors='w', linewidths=0.5, alpha=0.6)
    fig.colorbar(cs, ax=ax, label='range D (m)')
    infeasible = data['converged'] & ~data['config_feasible']
    if infeasible.any():
        ax.contourf(
            X,
            Y,
            np.where(infeasible, 1.0, np.nan),
            levels=[0.5, 1.5],
            colors='none',
            hatches=['//'],
        )
        ax.plot([], [], ' ', label='hatched: configurationally infeasible')
    _boundaries(ax, data, X, Y)
    b = best_point(data, data['config_feasible'])
    if b:
        ax.plot(
            X[b['j']],
            Y[b['i']],
            'w*',
            ms=15,
            mec='k',
            ls='none',
            label=f'best feasible point: D = {b["range"]:.0f} m',
        )
    _failures(ax, data, X, Y, kinds=['level trim failed', 'analysis failed'])
    return _finish(fig, ax, xl, yl, 'Straight level flight: range and configurational limits', path)


def plot_maneuver_time_map(data, path=None):
    """
    Minimum maneuver time T_mocp over the map, with the points where it could not be solved.

    Parameters
    ----------
    data : dict
        Output of `read_map`.
    path : str or Path or None
        PNG file to write.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    plt = _pyplot()
    X, Y, xl, yl, xs, ys = _axes(data)
    fig, ax = plt.subplots(figsize=(7.5, 5.8))
    t = np.ma.masked_invalid(data['maneuver_time'])
    if t.count() >= 4:
        # the colours resolve the times near the limits; the few very slow turns (up to the
        # 60 s bound of T) share the top colour
        lo, top = float(t.min()), float(t.max())
        hi = min(top, max(2.0 * float(np.max(data['max_time'])), lo + 1.0))
        cs = ax.contourf(
            X,
            Y,
            t,
            levels=np.linspace(lo, hi, 21),
            cmap='plasma_r',
            extend='max' if top > hi else 'neither',
        )
        fig.colorbar(cs, ax=ax, label='T_mocp (s)', format='%.1f')
        for k, tmax in enumerate(data['max_time']):
            if np.nanmin(t) < tmax < np.nanmax(t):
                ax.contour(
                    X,
                    Y,
                    t,
                    levels=[tmax],
                    colors='k',
                    linewidths=1.5,
                    linestyles=['-', '--', ':', '-.'][k % 4],
                )
                ax.plot(
                    [],
                    [],
                    color='k',
                    ls=['-', '--', ':', '-.'][k % 4],
                    label=f'T_mocp = {tmax:g} s',
                )
    _failures(ax, data, X, Y)
    return _finish(fig, ax, xl, yl, 'Minimum time of the heading change, T_mocp', path)


def plot_feasible_map(data, path=None):
    """
    Feasible regions for each T_max, the unconstrained optimum, and the best point of each.

    Parameters
    ----------
    data : dict
        Output of `read_map`.
    path : str or Path or None
        PNG file to write.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    plt = _pyplot()
    X, Y, xl, yl, xs, ys = _axes(data)
    fig, ax = plt.subplots(figsize=(7.5, 5.8))
    rng = np.ma.masked_invalid(data['range'])
    cs = ax.contour(X, Y, rng, levels=12, colors='grey', linewidths=0.6)
    ax.clabel(cs, fontsize=6, fmt='%.0f')
    base = data['config_feasible'] & data['turn_feasible']
    if base.any():
        ax.contourf(X, Y, base.astype(float), levels=[0.5, 1.5], colors=['0.85'])
        ax.plot([], [], 's', color='0.85', ms=9, label='feasible without the maneuver constraint')
    tmaxes = data['max_time']
    order = np.argsort(tmaxes)[::-1]  # loosest first, so that tighter regions are drawn on top
    cmap = plt.get_cmap('viridis')
    best = best_points(data)
    for rank, k in enumerate(order):
        color = cmap(0.25 + 0.6 * rank / max(1, len(order) - 1))
        f = data['feasible'][..., k]
        tmax = float(tmaxes[k])
        if f.any():
            ax.contourf(
                X, Y, np.where(f, 1.0, np.nan), levels=[0.5, 1.5], colors=[color], alpha=0.75
            )
        b = best['by_max_time'][tmax]
        label = f'T_max = {tmax:g} s: {int(f.sum())} points'
        label += f', best D = {b["range"]:.0f} m' if b else ' (none feasible)'
        ax.plot([], [], 's', color=color, ms=9, label=label)
        if b:
            ax.plot(X[b['j']], Y[b['i']], 'o', color=color, mec='k', ms=9, ls='none')
    u = best['unconstrained']
    if u:
        ax.plot(
            X[u['j']],
            Y[u['i']],
            '*',
            color='w',
            mec='k',
            ms=16,
            ls='none',
            label=f'unconstrained optimum (no maneuver limit): D = {u["range"]:.0f} m, '
            f'T_mocp = {u["maneuver_time"]:.2f} s',
        )
    _failures(ax, data, X, Y)
    turn = ' and the turn trim' if data['has_turn'] else ''
    return _finish(
        fig,
        ax,
        xl,
        yl,
        f'Feasible regions: configurational limits{turn}, and T_mocp <= T_max',
        path,
    )


def write_map_plots(cases_sql, out_dir=None, data=None):
    """
    Make the three map plots from a map's recorder file(s).

    Parameters
    ----------
    cases_sql : str or Path
        ``DIR/cases.sql`` of a map (or the stem of its per-rank files).
    out_dir : str or Path or None
        Where to write (default: beside the recorder file).
    data : dict or None
        `read_map` of ``cases_sql``, if the caller has read it already (it is not read again).

    Returns
    -------
    list of Path
        The PNG files written.
    """
    plt = _pyplot()
    if data is None:
        data = read_map(cases_sql)
    out = Path(out_dir) if out_dir is not None else Path(cases_sql).parent
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fn, name in (
        (plot_range_map, 'map_range.png'),
        (plot_maneuver_time_map, 'map_maneuver_time.png'),
        (plot_feasible_map, 'map_feasible.png'),
    ):
        fig = fn(data, out / name)
        plt.close(fig)
        paths.append(out / name)
    return paths
