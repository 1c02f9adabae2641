"""
The optimization history of a recorder file (the reference's Figs. 10 to 12), drawn.

The constraints are drawn one line per family (the worst entry of each), the design variables
apart from the unknowns of the subsystems (the trims); `history_data` reads the arrays.
"""

from pathlib import Path

import numpy as np

from scmdao.core.output import save_figure
from scmdao.problem.plots.history_data import history_data, subsystem_label
from scmdao.problem.plots.markers import mark_on_axis

#: Linear range of the symmetric-log axis of the constraint panel.
_LINTHRESH = 1e-6
_STAGE_COLORS = ['#4c72b0', '#55a868', '#8172b3', '#ccb974', '#64b5cd', '#937860', '#8c8c8c']
_LINESTYLES = ['-', '--', '-.', ':']
#: Line colours of the unknowns of each subsystem (one per trim) in the history.
_GROUP_COLORS = ['tab:blue', 'tab:orange', 'tab:green', 'tab:purple']


def _stage_runs(stages):
    """Contiguous runs of equal stage: list of (stage, first index, last index)."""
    runs = []
    for k, s in enumerate(stages):
        if runs and runs[-1][0] == s:
            runs[-1][2] = k
        else:
            runs.append([s, k, k])
    return [tuple(r) for r in runs]


def _styles(labels, names):
    """Line colour per variable name and line style per entry of a vector variable."""
    import matplotlib

    cmap = matplotlib.colormaps['tab20']
    order = list(dict.fromkeys(names[lb] for lb in labels))
    # the ten dark shades of tab20 first, then the ten light ones
    colors = {nm: cmap((2 * k) % 20 + (k // 10) % 2) for k, nm in enumerate(order)}
    seen = {}
    styles = {}
    for lb in labels:
        nm = names[lb]
        j = seen.get(nm, 0)
        seen[nm] = j + 1
        styles[lb] = (colors[nm], _LINESTYLES[j % len(_LINESTYLES)])
    return styles


def _family_styles(keys):
    """Colour per constrained quantity, line style per subsystem (level trim solid, turn dashed)."""
    import matplotlib

    cmap = matplotlib.colormaps['tab10']
    quantities = list(dict.fromkeys(q for _, q in keys.values()))
    groups = list(dict.fromkeys(g for g, _ in keys.values() if g))
    styles = {}
    for label, (group, quantity) in keys.items():
        ls = _LINESTYLES[groups.index(group) % len(_LINESTYLES)] if group else '-'
        styles[label] = (cmap(quantities.index(quantity) % 10), ls)
    return styles


def _mark_failures(ax, it, label=True):
    """Red crosses along the bottom of a panel at the failed cases."""
    mark_on_axis(ax, it, label=f'failed analysis ({it.size})' if label else None)


def _spread(y, gap, top):
    """Heights near ``y`` (any order), at least ``gap`` apart and not above ``top`` if they fit."""
    order = np.argsort(y)
    z = np.asarray(y, dtype=float)[order].copy()
    for k in range(1, z.size):
        z[k] = max(z[k], z[k - 1] + gap)
    if z.size and z[-1] > top:
        z[-1] = top
        for k in range(z.size - 2, -1, -1):
            z[k] = min(z[k], z[k + 1] - gap)
    out = np.empty_like(z)
    out[order] = z
    return out


def _label_ends(ax, series, styles):
    """Name each line at the right edge of the panel, at the height of its last point."""
    ends = {lb: np.flatnonzero(np.isfinite(x)) for lb, x in series.items()}
    labels = [lb for lb, k in ends.items() if k.size]
    if not labels:
        return
    y = np.array([series[lb][ends[lb][-1]] for lb in labels])
    ylo, yhi = ax.get_ylim()
    pos = _spread(y, 0.075 * (yhi - ylo), yhi - 0.02 * (yhi - ylo))
    for lb, y1 in zip(labels, pos, strict=True):
        ax.text(
            1.005,
            y1,
            lb,
            transform=ax.get_yaxis_transform(),
            va='center',
            ha='left',
            fontsize=8,
            color=styles[lb][0],
            clip_on=False,
        )


def _shade_stages(axs, stages):
    """Shade the contiguous stages of a run on every panel and name them above the first."""
    runs = _stage_runs(stages)
    if not any(s for s, _, _ in runs):
        return False
    order = list(dict.fromkeys(s for s, _, _ in runs))
    for s, a, b in runs:
        color = _STAGE_COLORS[order.index(s) % len(_STAGE_COLORS)]
        for ax in axs:
            ax.axvspan(a - 0.5, b + 0.5, color=color, alpha=0.10, lw=0, zorder=0)
            ax.axvline(a - 0.5, color=color, lw=0.8, alpha=0.6, zorder=0)
        axs[0].text(
            0.5 * (a + b),
            1.01,
            s or '(none)',
            transform=axs[0].get_xaxis_transform(),
            ha='center',
            va='bottom',
            fontsize=8,
            color=color,
            rotation=0 if b - a >= 3 else 60,
        )
    return True


def _objective_panel(ax, data, cases_sql, staged):
    it, failed = data['iteration'], data['failed']
    name, units = data['objective_name'], data['objective_units']
    ax.plot(it, data['objective'], '.-', color='k', lw=1.2, ms=4)
    _mark_failures(ax, failed)
    ax.set_ylabel(f'{name} ({units})' if units else str(name))
    ok = np.flatnonzero(np.isfinite(data['objective']))
    if ok.size:
        last = ok[-1]
        ax.annotate(
            f'{data["objective"][last]:.5g}',
            (last, data['objective'][last]),
            textcoords='offset points',
            xytext=(-4, 6),
            ha='right',
            fontsize=9,
        )
    ax.set_title(
        f'(a) objective: {name}{"; stages shaded" if staged else ""}   [{Path(cases_sql).name}: '
        f'{it.size} driver cases, {data["n_failed"]} failed]',
        fontsize=10,
        pad=16 if staged else 6,
    )
    if failed.size:
        ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=8)


def _constraint_panel(ax, data):
    it = data['iteration']
    ax.axhspan(_LINTHRESH, 1e6, color='red', alpha=0.05, lw=0, zorder=0)
    ax.axhline(0.0, color='k', lw=0.8)
    families = data['families']
    styles = _family_styles(data['family_keys'])
    for lb, gv in families.items():
        color, ls = styles[lb]
        ax.plot(it, gv, ls, color=color, lw=1.3, label=lb)
    _mark_failures(ax, data['failed'], label=False)
    ax.set_yscale('symlog', linthresh=_LINTHRESH)
    finite = np.concatenate([v[np.isfinite(v)] for v in families.values()] + [[0.0]])
    top = max(10.0 * _LINTHRESH, 2.0 * finite.max())
    bottom = min(-10.0 * _LINTHRESH, 2.0 * finite.min())
    ax.set_ylim(bottom, top)
    ax.set_ylabel('worst normalized violation g\n(feasible g <= 0; symlog, linear |g| < 1e-6)')
    ax.set_title(
        '(b) constraints, one line per family: the worst entry of g = max(lower - v, v - upper) '
        '/ scale, residuals |r| / ref (red band: infeasible)',
        fontsize=10,
    )
    if families:
        ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=7.5)


def _design_panel(ax, data, labels, title, legend_by_group=False):
    """Normalized design variables: named at the line ends, or one legend entry per subsystem."""
    it, failed = data['iteration'], data['failed']
    if legend_by_group:
        groups = list(dict.fromkeys(data['unknown_groups'][lb] for lb in labels))
        styles = {
            lb: (_GROUP_COLORS[groups.index(data['unknown_groups'][lb]) % 4], '-') for lb in labels
        }
    else:
        styles = _styles(labels, data['design_names'])
    for lb in labels:
        color, ls = styles[lb]
        ax.plot(it, data['design'][lb], ls, color=color, lw=0.9 if legend_by_group else 1.3)
        if failed.size:
            ax.plot(failed, data['failed_design'][lb], 'x', color='red', ms=6, mew=1.5)
    ax.set_title(title, fontsize=10)
    ax.set_ylabel('(x - lower) / (upper - lower)')
    if legend_by_group:
        for g in groups:
            k = sum(1 for lb in labels if data['unknown_groups'][lb] == g)
            color = _GROUP_COLORS[groups.index(g) % 4]
            ax.plot([], [], color=color, lw=1.2, label=f'{subsystem_label(g)} unknowns ({k})')
        ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=7.5)
    else:
        ax.axhline(0.0, color='k', lw=0.6)
        ax.axhline(1.0, color='k', lw=0.6)
        ax.set_ylim(-0.05, 1.05)
        _label_ends(ax, {lb: data['design'][lb] for lb in labels}, styles)


def plot_history(cases_sql, path=None):
    """
    Plot the optimization history of a recorder file (the reference's Figs. 10 to 12).

    Panels against the driver iteration (the recorded driver cases ordered by the recorder's
    counter): (a) the objective; (b) the constraints, one line per family (`history_data`): the
    worst normalized violation ``g`` of its entries (feasible where ``g <= 0``) on a
    symmetric-log axis, linear within 1e-6; (c) the design variables of the model's top level,
    normalized by their bounds to [0, 1] and named at the right edge; (d), when there are any,
    the design variables that are unknowns of a subsystem (the trim unknowns), normalized the
    same way, one colour and one legend entry per subsystem. Cases whose ``success`` is 0 (failed
    analyses) are red crosses: along the bottom of panels (a) and (b), where the recorded outputs
    are not those of the failed point, and at the attempted design in (c) and (d). Stages named
    by a case-name prefix (``search_rank0:...|7``, RandomRestart) are shaded and labelled.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file (e.g. a study's ``cases.sql``).
    path : str, Path or None
        Write the figure there (PNG) when given.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure.
    data : dict
        The plotted arrays (`history_data`).
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    data = history_data(cases_sql)
    it = data['iteration']
    unknowns = [lb for lb in data['design'] if lb in data['unknown_groups']]
    top_level = [lb for lb in data['design'] if lb not in data['unknown_groups']]
    heights = [2.2, 3.4] + ([2.8] if top_level else []) + ([2.0] if unknowns else [])
    fig, axs = plt.subplots(
        len(heights),
        1,
        figsize=(13, 1.2 + sum(heights)),
        sharex=True,
        layout='constrained',
        height_ratios=heights,
    )
    plt.close(fig)  # the caller owns the figure; pyplot keeps no reference
    staged = _shade_stages(axs, data['stages'])
    _objective_panel(axs[0], data, cases_sql, staged)
    _constraint_panel(axs[1], data)
    k = 2
    if top_level:
        _design_panel(axs[k], data, top_level, '(c) design variables, normalized by their bounds')
        k += 1
    if unknowns:
        _design_panel(
            axs[k],
            data,
            unknowns,
            f'({"cd"[k - 2]}) trim unknowns (the design variables of the trim subsystems), '
            'normalized by their bounds',
            legend_by_group=True,
        )
    for ax in axs:
        ax.grid(alpha=0.3)
    axs[-1].set_xlabel('driver iteration (recorded driver case, in recorder order)')
    axs[-1].set_xlim(-0.5, it[-1] + 0.5)
    axs[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    if path is not None:
        save_figure(fig, path, dpi=110)
    return fig, data
