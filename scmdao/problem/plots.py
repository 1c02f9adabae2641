"""
Plots of a study from its recorder file: the optimization history and the vehicle, to scale.

`plot_history` draws the reference's Figs. 10 to 12 (objective, constraints and design variables
against the driver iteration) from ``cases.sql`` alone: the bounds, equality targets and scaling
of every constraint and design variable come from the metadata the `om.SqliteRecorder` stores
(``CaseReader.problem_metadata['variables']`` for the responses, ``['design_vars']`` for the
design variables, all bounds unscaled). The constraints are drawn one line per family (the worst
entry of each), the design variables apart from the unknowns of the subsystems (the trims).
`plot_configuration` draws the nominal vehicle and the last successful recorded design in side
view and in section at the fins, each in its steady cavity at level trim.
"""

import json
from pathlib import Path

import numpy as np

from scmdao.core.output import save_figure
from scmdao.core.recording import case_stage, driver_cases
from scmdao.core.violation import bound_array, constraint_margin
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.geometry.mass import mass_properties

#: Linear range of the symmetric-log axis of the constraint panel.
_LINTHRESH = 1e-6
_STAGE_COLORS = ['#4c72b0', '#55a868', '#8172b3', '#ccb974', '#64b5cd', '#937860', '#8c8c8c']
_LINESTYLES = ['-', '--', '-.', ':']
#: Line colours of the unknowns of each subsystem (one per trim) in the history.
_GROUP_COLORS = ['tab:blue', 'tab:orange', 'tab:green', 'tab:purple']


def _flat(value, meta):
    """A recorded value as a flat array of the response's size (applying its indices)."""
    v = np.asarray(value, dtype=float).ravel()
    size = int(meta.get('size') or v.size)
    if v.size != size and meta.get('indices') is not None:
        try:
            v = v[np.asarray(meta['indices'], dtype=int).ravel()]
        except (TypeError, ValueError, IndexError):
            pass
    return v


def _of_type(variables, kind):
    """The responses of a type ('obj' or 'con') in ``problem_metadata['variables']``."""
    return {k: m for k, m in variables.items() if isinstance(m, dict) and m.get('type') == kind}


def _label(name, i, size):
    return name if size == 1 else f'{name}[{i}]'


def _num(v):
    return f'{v:.4g}'


def _relation(eq, lo, hi):
    """The bound of one constraint entry as text ('= 0', '>= 0', 'in [a, b]'), or None."""
    if np.isfinite(eq):
        return f'= {_num(eq)}'
    if np.isfinite(lo) and np.isfinite(hi):
        return f'in [{_num(lo)}, {_num(hi)}]'
    if np.isfinite(hi):
        return f'<= {_num(hi)}'
    if np.isfinite(lo):
        return f'>= {_num(lo)}'
    return None


def _split(name):
    """'level_trim.fin_immersion' -> ('level_trim', 'fin_immersion'); 'mass' -> ('', 'mass')."""
    group, _, quantity = name.rpartition('.')
    return group, quantity


def _pretty(group):
    return group.replace('_', ' ')


def _families(g, relations, con_names, equality):
    """
    Group the constraint entries into families, one line of the history each.

    The equality constraints of a subsystem (a trim's residuals) are one family; every other
    constraint is a family of its own (its worst entry). Returns the families' worst ``g``, their
    entry labels and their (subsystem, quantity) keys, by family label.
    """
    fam = {}
    for label, name in con_names.items():
        group, quantity = _split(name)
        key = (group, '') if equality[label] and group else (group, quantity)
        fam.setdefault(key, []).append(label)
    out, members, keys = {}, {}, {}
    for (group, quantity), labels in fam.items():
        where = f'{_pretty(group)}: ' if group else ''
        if quantity == '':
            label = f'{where}residuals ({len(labels)}), max |r| / ref'
            targets = {relations[lb].split(',')[0] for lb in labels}
            text = targets.pop() if len(targets) == 1 else None
        else:
            label = f'{where}{quantity}'
            if len(labels) > 1:
                label += f', worst of {len(labels)}'
            texts = {relations[lb] for lb in labels}
            text = texts.pop() if len(texts) == 1 else 'bounds per entry'
        label = f'{label} ({text})' if text else label
        with np.errstate(invalid='ignore'):
            out[label] = np.max(np.vstack([g[lb] for lb in labels]), axis=0)
        members[label] = labels
        keys[label] = (group, quantity)
    return out, members, keys


def history_data(cases_sql):
    """
    The arrays `plot_history` draws, read from a recorder file alone.

    Parameters
    ----------
    cases_sql : str or Path
        An `om.SqliteRecorder` file with driver cases (design variables, objectives and
        constraints recorded).

    Returns
    -------
    dict
        ``iteration`` (N,) index of each driver case in the order of the recorder's counter;
        ``counter`` (N,), ``names`` and ``stages`` (the case-name prefix, '' without one);
        ``success`` (N,) bool; ``failed`` indices of the cases with ``success == 0`` and
        ``n_failed``; ``objective_name``, ``objective_units`` and ``objective`` (N,), NaN at failed
        cases; ``constraints`` label -> (N,) normalized violation ``g`` of every constraint entry
        (feasible where ``g <= 0``; `scmdao.core.violation.constraint_margin` divided by the
        constraint's driver scaling ``1 / |total_scaler|``), NaN at failed cases, with
        ``constraint_relations`` label -> text of its bound and ``constraint_names`` label ->
        response name; ``families`` family label -> (N,) the largest ``g`` of its entries (the
        equality constraints of a subsystem, a trim's residuals, are one family; any other
        constraint is one; NaN where an entry is NaN), ``family_members`` family label -> its entry
        labels and ``family_keys`` family label -> (subsystem, quantity); ``design`` label -> (N,)
        normalized design variable ``(x - lower) / (upper - lower)``, NaN at failed cases, and
        ``failed_design`` label -> (n_failed,) the normalized design each failed case tried (a
        failed case's design variables are those of the attempted point; its outputs are not);
        ``design_names`` label -> design-variable name; ``unknown_groups`` label -> subsystem, for
        the design variables that are unknowns of a subsystem (named ``group.name``, the trim
        unknowns), which `plot_history` draws apart.
    """
    cr, cases = driver_cases(cases_sql)
    pm = cr.problem_metadata
    variables = pm.get('variables', {})
    n = len(cases)
    success = np.array([bool(c.success) for c in cases])
    failed = np.flatnonzero(~success)
    out = {
        'iteration': np.arange(n),
        'counter': np.array([c.counter for c in cases]),
        'names': [c.name for c in cases],
        'stages': [case_stage(c.name) for c in cases],
        'success': success,
        'failed': failed,
        'n_failed': int(failed.size),
    }

    # objective
    obj_meta = _of_type(variables, 'obj')
    objs = [c.get_objectives(scaled=False) for c in cases]
    obj_name = next(iter(obj_meta), None) or next(iter(objs[0]), None)
    obj = np.full(n, np.nan)
    units = None
    if obj_name is not None:
        for k, vals in enumerate(objs):
            if success[k] and obj_name in vals:
                obj[k] = float(np.ravel(vals[obj_name])[0])
        units = obj_meta.get(obj_name, {}).get('units')
        if units is None:
            try:
                io = cases[-1].get_io_metadata(
                    iotypes='output', metadata_keys=['units'], includes=[obj_name]
                )
                units = next((m['units'] for m in io.values() if m['prom_name'] == obj_name), None)
            except Exception:  # older readers: units are only a label
                units = None
    out.update({'objective_name': obj_name, 'objective_units': units, 'objective': obj})

    # constraints: normalized violation, feasible <= 0
    con_meta = _of_type(variables, 'con')
    cons = [c.get_constraints(scaled=False) for c in cases]
    g, relations, con_names, equality = {}, {}, {}, {}
    for name, meta in con_meta.items():
        size = int(meta.get('size') or np.size(cons[0].get(name, 1)))
        eq, lo, hi = (bound_array(meta.get(k), size) for k in ('equals', 'lower', 'upper'))
        sc = meta.get('total_scaler')
        sc = np.ones(size) if sc is None else np.abs(np.broadcast_to(np.ravel(sc), (size,)))
        vals = np.full((n, size), np.nan)
        for k, cv in enumerate(cons):
            if success[k] and name in cv:
                vals[k] = _flat(cv[name], meta)[:size]
        margin = constraint_margin(
            vals.ravel(), np.tile(lo, n), np.tile(hi, n), np.tile(eq, n)
        ).reshape(n, size)
        for i in range(size):
            rel = _relation(eq[i], lo[i], hi[i])
            if rel is None:
                continue
            scale = 1.0 / sc[i] if sc[i] > 0 else 1.0
            label = _label(name, i, size)
            g[label] = margin[:, i] / scale
            relations[label] = f'{rel}, /{_num(scale)}' if scale != 1.0 else rel
            con_names[label] = name
            equality[label] = bool(np.isfinite(eq[i]))
    families, members, keys = _families(g, relations, con_names, equality)
    out.update(
        {
            'constraints': g,
            'constraint_relations': relations,
            'constraint_names': con_names,
            'families': families,
            'family_members': members,
            'family_keys': keys,
        }
    )

    # design variables: (x - lower) / (upper - lower)
    dvs = [c.get_design_vars(scaled=False) for c in cases]
    design, failed_design, dv_names, groups = {}, {}, {}, {}
    for meta in pm.get('design_vars', {}).values():
        name = meta['name']
        size = int(meta.get('size') or np.size(dvs[0].get(name, 1)))
        lo, hi = bound_array(meta.get('lower'), size), bound_array(meta.get('upper'), size)
        vals = np.full((n, size), np.nan)
        for k, dv in enumerate(dvs):
            if name in dv:
                vals[k] = np.asarray(dv[name], dtype=float).ravel()[:size]
        for i in range(size):
            v = vals[:, i]
            a, b = lo[i], hi[i]
            if not (np.isfinite(a) and np.isfinite(b) and b > a):
                # no finite bounds: normalize by the range of the history instead
                a, b = np.nanmin(v), np.nanmax(v)
                b = a + 1.0 if not b > a else b
            x = (v - a) / (b - a)
            label = _label(name, i, size)
            failed_design[label] = x[failed]
            design[label] = np.where(success, x, np.nan)
            dv_names[label] = name
            group, _ = _split(name)
            if group:
                groups[label] = group
    out.update(
        {
            'design': design,
            'failed_design': failed_design,
            'design_names': dv_names,
            'unknown_groups': groups,
        }
    )
    return out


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


def mark_on_axis(ax, x, label=None, color='red', height=0.03, ms=7, mew=1.8, zorder=5):
    """Crosses along the bottom of a panel at abscissae ``x`` (points that have no value)."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return
    ax.plot(
        x,
        np.full(x.size, height),
        'x',
        color=color,
        ms=ms,
        mew=mew,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=label,
        zorder=zorder,
    )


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
            ax.plot([], [], color=color, lw=1.2, label=f'{_pretty(g)} unknowns ({k})')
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


# ------------------------------------------------------------------------------------------
# configuration

#: Colours of the cavity (outline, fill) and of the fin spans outside it.
_CAVITY_COLOR, _CAVITY_FILL, _WET_COLOR = '#138d90', '#d3eef0', '#c0392b'
#: The trim unknowns as recorded by the study model, in the order of the trim's 15 unknowns.
_TRIM_OUTPUTS = (
    ('attitude', 3),
    ('body_velocity', 3),
    ('body_rates', 3),
    ('thrust', 1),
    ('cavitator_angle', 1),
    ('fin_angles', 4),
)
#: Width of the section panel over its height.
_SECTION_WIDTH = 1.3


def _optimal_case(cases):
    """The last successful driver case (the last case if none succeeded)."""
    ok = [c for c in cases if c.success]
    return ok[-1] if ok else cases[-1]


def _case_design(case):
    """Design and fixed values of a case: design variables, else recorded outputs, else nominal."""
    nom = nominal_design()
    dvs = case.get_design_vars(scaled=False)
    design, source = {}, {}
    for n in DESIGN_INPUTS:
        if n in dvs:
            design[n], source[n] = float(np.ravel(dvs[n])[0]), 'design variable'
            continue
        try:
            design[n], source[n] = float(np.ravel(case.get_val(n))[0]), 'recorded'
        except (KeyError, RuntimeError, ValueError):
            design[n], source[n] = float(nom[n]), 'nominal'
    return design, source


def _recorded(case, name, size=None):
    """A recorded value (a float, or a flat array of ``size``), None if the case lacks it."""
    try:
        v = np.asarray(case.get_val(name), dtype=float).ravel()
    except (KeyError, RuntimeError, ValueError):
        return None
    if size is None:
        return float(v[0])
    return v if v.size == size else None


def _recorded_trim(case, group='level_trim'):
    """The 15 trim unknowns a case recorded for a trim group, or None."""
    parts = [_recorded(case, f'{group}.{name}', size) for name, size in _TRIM_OUTPUTS]
    if any(p is None for p in parts):
        return None
    z = np.concatenate(parts)
    # a trim needs a finite state moving forward (a recorder of some other model may not hold one)
    return z if np.all(np.isfinite(z)) and z[3] > 0.0 else None


def _environment(case, speed):
    """
    The environment of a recorded case, as far as the cavity needs it.

    The default environment, at the running depth that gives the recorded cavitation number
    (the cavity depends on the environment through sigma alone).
    """
    from scmdao.cavity.cavity import cavitation_number
    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT

    env = DEFAULT_ENVIRONMENT
    sigma = _recorded(case, 'cavitation_number')
    if sigma is None or not np.isclose(sigma, cavitation_number(speed, env), rtol=1e-12, atol=0):
        if sigma is None:
            return env
        dp = sigma * 0.5 * env.water_density * speed**2
        depth = (dp + env.cavity_pressure - env.atmospheric_pressure) / (
            env.water_density * env.gravity
        )
        try:
            env = env.updated(depth=float(depth))
        except ValueError:
            pass
    return env


def _level_trim(design, case, env):
    """
    The level trim of a design: the one the case recorded, else the lowest-thrust trim.

    Returns the 15 unknowns (or None when no trim converges) and where they came from.
    """
    z = _recorded_trim(case) if case is not None else None
    if z is not None:
        return z, 'recorded'
    from scmdao.trim.solve import feasible_or_unconstrained_trim

    try:
        r = feasible_or_unconstrained_trim(design, env=env)
    except ValueError:
        return None, 'no trim'
    if not r.success:
        return None, 'no trim'
    return np.asarray(r.vector, dtype=float), 'solved' if r.feasible else 'solved, infeasible'


def cavity_at_trim(design, unknowns, env=None, n=400, x_end=None):
    """
    The steady cavity around a vehicle in a trim, in body axes, and the fins' immersion in it.

    The section at station x has the radius of the Logvinovich cavity
    (`scmdao.cavity.cavity.section_radius`) and is centred off the body axis by the cavity
    memory (`scmdao.cavity.memory.section_offset`) for the trim's body velocity, rates and
    attitude; the values at the fins and the afterbody are those of `scmdao.dynamics.loads.loads`
    at the trim state, so that they are the model's.

    Parameters
    ----------
    design : Mapping
        Design and fixed values (SI).
    unknowns : array_like or None
        The 15 trim unknowns (`scmdao.trim.residuals.TRIM_UNKNOWNS` order); None draws the
        cavity of straight flight at zero incidence (no offset), with no fin values.
    env : Environment or None
        The environment (default `scmdao.cavity.environment.DEFAULT_ENVIRONMENT`).
    n : int
        Number of equally spaced stations of the outline (the fin and afterbody stations are
        added).
    x_end : float or None
        Last station (default the vehicle length).

    Returns
    -------
    dict
        ``x`` (m,) stations, ``radius`` (m,) r_c(x), ``offset`` (m, 2) the (b2, b3) centre of
        each section (b3 up), ``sigma``; with a trim also ``pitch`` (rad), ``incidence``
        atan2(w, u) (rad),
        ``fin_radius`` and ``fin_offset`` (the section at the fins), ``fin_immersion`` (4, m:
        span outside the cavity, fins up, starboard, down, port), ``afterbody_radius``,
        ``cavity_clearance`` and ``planing_depth`` (m).
    """
    from scmdao.cavity.cavity import cavitation_number, section_radius
    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
    from scmdao.cavity.memory import section_offset
    from scmdao.dynamics.kinematics import rotation_matrix
    from scmdao.dynamics.loads import loads
    from scmdao.dynamics.vehicle import DEFAULT_OPTIONS, Vehicle
    from scmdao.trim.residuals import TRIM_SLICES, trim_control, trim_state

    env = env or DEFAULT_ENVIRONMENT
    opts = DEFAULT_OPTIONS
    x_end = design['length'] if x_end is None else x_end
    # the stations of the fins and the afterbody are points of the outline
    stations = [design['fin_root_x'], design['length'] - design['aft_length']]
    x = np.union1d(np.linspace(0.0, x_end, n), [s for s in stations if 0.0 <= s <= x_end])
    if unknowns is None:
        sigma = cavitation_number(design['speed'], env)
        r = section_radius(design['cavitator_diameter'], sigma, x, opts.smooth)
        return {'x': x, 'radius': np.asarray(r), 'offset': np.zeros((x.size, 2)), 'sigma': sigma}
    z = np.asarray(unknowns, dtype=float)
    veh = Vehicle(design, env=env, opts=opts)
    ld = loads(veh, trim_state(z), trim_control(z))
    sigma = float(ld['sigma'])
    roll, pitch, yaw = z[TRIM_SLICES['attitude']]
    up = rotation_matrix(roll, pitch, yaw)[2]
    e2, e3 = section_offset(
        x,
        tuple(z[TRIM_SLICES['body_velocity']]),
        tuple(z[TRIM_SLICES['body_rates']]),
        tuple(up),
        env.gravity,
    )
    offset = np.column_stack([np.broadcast_to(e2, x.shape), np.broadcast_to(e3, x.shape)])
    return {
        'x': x,
        'radius': np.asarray(section_radius(veh.cavitator_diameter, sigma, x, opts.smooth)),
        'offset': offset,
        'sigma': sigma,
        'pitch': float(pitch),
        'incidence': float(np.arctan2(z[5], z[3])),
        'fin_radius': float(ld['cavity_radius_fin']),
        'fin_offset': tuple(float(e) for e in ld['cavity_offset_fin']),
        'fin_immersion': np.array([float(d) for d in ld['fin_immersion']]),
        'afterbody_radius': float(ld['cavity_radius_afterbody']),
        'cavity_clearance': float(ld['cavity_clearance']),
        'planing_depth': float(ld['planing_depth']),
    }


def _body_radius(d, x):
    """Radius of the body at station x (frustum, cylinder, aft tube)."""
    if x <= d['cone_length']:
        return d['nose_radius'] + (d['radius'] - d['nose_radius']) * x / d['cone_length']
    if x <= d['length'] - d['aft_length']:
        return d['radius']
    return d['aft_radius']


def _outline(d):
    """Upper outline of the body in side view: x, r from the nose to the tail."""
    xa = d['length'] - d['aft_length']
    x = [0.0, 0.0, d['cone_length'], xa, xa, d['length'], d['length']]
    r = [0.0, d['nose_radius'], d['radius'], d['radius'], d['aft_radius'], d['aft_radius'], 0.0]
    return np.array(x), np.array(r)


def _draw_cavity(ax, cav):
    """The cavity walls in side view (the b1-b3 plane), filled, labelled 'cavity'."""
    x, r, e3 = cav['x'], cav['radius'], cav['offset'][:, 1]
    ax.fill_between(x, e3 - r, e3 + r, color=_CAVITY_FILL, lw=0, zorder=0.5)
    ax.plot(x, e3 + r, color=_CAVITY_COLOR, lw=1.3, label='cavity', zorder=1)
    ax.plot(x, e3 - r, color=_CAVITY_COLOR, lw=1.3, zorder=1)


def _fin_parts(d, cav, i):
    """Radii (from the axis) of fin i's root, the cavity wall along it and its tip."""
    root, tip = d['radius'], d['radius'] + d['fin_span']
    if cav is None or 'fin_immersion' not in cav:
        return root, tip, tip
    wall = min(max(tip - cav['fin_immersion'][i], root), tip)
    return root, wall, tip


def _draw_vehicle(ax, d, color, label=None, fill=True, lw=1.4, ls='-', cav=None):
    """
    Draw the body, the cavitator and fins 1 (up) and 3 (down) in side view.

    With ``cav`` (`cavity_at_trim`), the part of each fin outside the cavity is in the wetted
    colour.
    """
    from matplotlib.patches import Rectangle

    x, r = _outline(d)
    xs = np.concatenate([x, x[::-1]])
    rs = np.concatenate([r, -r[::-1]])
    if fill:
        ax.fill(xs, rs, color=color, alpha=0.25, lw=0, zorder=2)
    ax.plot(xs, rs, color=color, lw=lw, ls=ls, label=label, zorder=2)
    ax.plot(
        [0.0, 0.0],
        [-d['cavitator_diameter'] / 2, d['cavitator_diameter'] / 2],
        color='k' if fill else color,
        lw=2.5 * lw,
        ls=ls,
        solid_capstyle='butt',
        label=None if not fill else f'{label} cavitator',
        zorder=3,
    )
    x0 = d['fin_root_x'] - d['fin_chord'] / 2
    for i, sign in ((0, 1.0), (2, -1.0)):
        root, wall, tip = _fin_parts(d, cav, i)
        for a, b, c, wet in ((root, wall, color, False), (wall, tip, _WET_COLOR, True)):
            if b - a <= 0.0:
                continue
            ax.add_patch(
                Rectangle(
                    (x0, sign * a if sign > 0 else -b),
                    d['fin_chord'],
                    b - a,
                    facecolor=c if fill else 'none',
                    alpha=(0.8 if wet else 0.45) if fill else 1.0,
                    edgecolor=c,
                    lw=lw,
                    ls=ls,
                    zorder=3,
                    label='fin span outside the cavity' if wet and i == 0 else None,
                )
            )


def _draw_section(ax, d, cav, color):
    """The section at the fins seen from aft: the body, the cavity and the four fins."""
    from matplotlib.patches import Circle

    from scmdao.hydro.fins import FIN_DIRECTIONS

    # seen from aft: starboard (-b2) to the right, b3 up
    ax.add_patch(Circle((0.0, 0.0), d['radius'], facecolor=color, alpha=0.25, edgecolor=color))
    if 'fin_radius' in cav:
        e2, e3 = cav['fin_offset']
        rc = cav['fin_radius']
        ax.add_patch(Circle((-e2, e3), rc, facecolor=_CAVITY_FILL, edgecolor='none', zorder=0.5))
        ax.add_patch(Circle((-e2, e3), rc, fill=False, edgecolor=_CAVITY_COLOR, lw=1.3, zorder=1))
        ax.plot([-e2], [e3], '+', color=_CAVITY_COLOR, ms=6)
    for i, (b2, b3) in enumerate(FIN_DIRECTIONS):
        root, wall, tip = _fin_parts(d, cav, i)
        h, v = -b2, b3
        ax.plot(
            [h * root, h * wall], [v * root, v * wall], color=color, lw=3, solid_capstyle='butt'
        )
        if tip > wall:
            ax.plot(
                [h * wall, h * tip],
                [v * wall, v * tip],
                color=_WET_COLOR,
                lw=3,
                solid_capstyle='butt',
            )
        if 'fin_immersion' in cav:
            text = f'{i + 1}: {1000 * cav["fin_immersion"][i]:.1f} mm'
        else:
            text = str(i + 1)
        if v:  # up and down: beside the tip
            ax.text(
                0.02 * tip, v * tip, text, ha='left', va='top' if v > 0 else 'bottom', fontsize=7
            )
        else:  # starboard and port: above the tip, on two lines
            ax.text(
                h * tip, 0.05 * tip, text.replace(': ', '\n'), ha='center', va='bottom', fontsize=7
            )
    ax.set_title('section at the fins, from aft:\nimmersion d_F of each fin', fontsize=9)
    ax.set_xlabel('starboard (m)')


def _nominal_range(cases_sql):
    """The nominal range of a study's ``summary.json`` next to the recorder file, if any."""
    p = Path(cases_sql).with_name('summary.json')
    try:
        return json.loads(p.read_text())['nominal']['range_m']
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _trim_text(cav, source):
    """The trim and the cavity in words, for a panel title."""
    if 'fin_immersion' not in cav:
        return f'cavity at zero incidence (no level trim found), sigma {cav["sigma"]:.4f}'
    hp = cav['planing_depth']
    aft = (
        f'afterbody planing {1000 * hp:.1f} mm deep'
        if hp > 0
        else f'afterbody {-1000 * hp:.1f} mm clear of the wall'
    )
    return (
        f'in its cavity at level trim ({source}): pitch {np.rad2deg(cav["pitch"]):.3f} deg, '
        f'incidence {np.rad2deg(cav["incidence"]):.3f} deg, sigma {cav["sigma"]:.4f}, {aft}'
    )


def plot_configuration(cases_sql, path=None):
    """
    Draw the nominal vehicle and the optimal one of a recorder file in their cavities, to scale.

    The optimal design is that of the last successful driver case: its design variables, and
    for the names that are not design variables the values recorded in that case (the fixed
    parameters), else the nominal ones. Each vehicle is drawn in side view (the body-axis
    b1-b3 plane: the frustum nose cone, ``nose_radius`` to ``radius`` over ``cone_length``, the
    cylinder, the aft tube, ``aft_radius`` over ``aft_length``, the cavitator disk, a bar of
    height ``cavitator_diameter`` at x = 0, and the fins up and down, ``fin_span`` by
    ``fin_chord`` centred on ``fin_root_x`` and rooted at ``radius``) and in section at the fins
    seen from aft (all four fins), inside its steady cavity at level trim (`cavity_at_trim`):
    the trim the case recorded for the optimal design, the lowest-thrust trim
    (`scmdao.trim.solve.trim`) for the nominal one or a recorder without trim unknowns. The part
    of each fin's span outside the cavity (its immersion d_F, S23) is drawn in red, and the
    immersions are given in the panel title. The environment is the default one at the running
    depth that reproduces the recorded cavitation number. The side views share one scale with
    equal aspect; the optimal one repeats the nominal outline dashed.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file (e.g. a study's ``cases.sql``).
    path : str, Path or None
        Write the figure there (PNG) when given.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure: side view and section of the nominal vehicle (axes 0 and 1), then of the
        optimal one (axes 2 and 3).
    data : dict
        ``nominal`` and ``optimal`` designs (name -> SI value), ``source`` (name -> where the
        optimal value came from: 'design variable', 'recorded' or 'nominal'), ``case_name``,
        ``range`` (the case's objective), ``speed``, ``mass`` (recorded, or None), the nominal
        ``nominal_range`` (from a ``summary.json`` next to the file, or None) and
        ``nominal_mass`` (mass model); ``nominal_cavity`` and ``optimal_cavity`` (what
        `cavity_at_trim` returns) and ``nominal_trim`` and ``optimal_trim`` (where each trim
        came from: 'recorded', 'solved', 'solved, infeasible' or 'no trim').
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    cr, cases = driver_cases(cases_sql)
    case = _optimal_case(cases)
    opt, source = _case_design(case)
    nom = {k: float(v) for k, v in nominal_design().items()}
    objs = case.get_objectives(scaled=False)
    rng = float(np.ravel(objs['range'])[0]) if 'range' in objs else _recorded(case, 'range')
    mass = _recorded(case, 'mass')
    nom_mass = float(mass_properties(nom).mass)
    nom_range = _nominal_range(cases_sql)
    env = _environment(case, opt['speed'])
    xmax = max(nom['length'], opt['length'])
    xlim = (-0.06 * xmax, 1.04 * xmax)
    z_opt, trim_opt = _level_trim(opt, case, env)
    z_nom, trim_nom = (
        (z_opt, trim_opt) if opt == nom and z_opt is not None else _level_trim(nom, None, env)
    )
    cav_nom = cavity_at_trim(nom, z_nom, env, x_end=xlim[1])
    cav_opt = cavity_at_trim(opt, z_opt, env, x_end=xlim[1])
    data = {
        'nominal': nom,
        'optimal': opt,
        'source': source,
        'case_name': case.name,
        'range': rng,
        'speed': opt['speed'],
        'mass': mass,
        'nominal_range': nom_range,
        'nominal_mass': nom_mass,
        'nominal_cavity': cav_nom,
        'optimal_cavity': cav_opt,
        'nominal_trim': trim_nom,
        'optimal_trim': trim_opt,
    }

    top = max(d['radius'] + d['fin_span'] for d in (nom, opt))
    for d, cav in ((nom, cav_nom), (opt, cav_opt)):
        inside = cav['x'] <= d['length']
        top = max(top, np.max(np.abs(cav['offset'][inside, 1]) + cav['radius'][inside]))
    top *= 1.15
    # size the figure so that the equal-aspect panels fill it
    width = (xlim[1] - xlim[0]) + 2.0 * _SECTION_WIDTH * top
    panel_h = 12.0 * (2.0 * top) / width
    fig, axs = plt.subplots(
        2,
        2,
        figsize=(13.5, 2 * panel_h + 2.6),
        sharey=True,
        layout='constrained',
        width_ratios=[xlim[1] - xlim[0], 2.0 * _SECTION_WIDTH * top],
    )
    plt.close(fig)
    axs[1, 0].sharex(axs[0, 0])
    axs[1, 1].sharex(axs[0, 1])
    _draw_cavity(axs[0, 0], cav_nom)
    _draw_vehicle(axs[0, 0], nom, 'tab:blue', label='nominal', cav=cav_nom)
    _draw_cavity(axs[1, 0], cav_opt)
    _draw_vehicle(
        axs[1, 0], nom, 'tab:blue', label='nominal (outline)', fill=False, lw=0.9, ls='--'
    )
    _draw_vehicle(axs[1, 0], opt, 'tab:orange', label='optimal', cav=cav_opt)
    _draw_section(axs[0, 1], nom, cav_nom, 'tab:blue')
    _draw_section(axs[1, 1], opt, cav_opt, 'tab:orange')

    def parts(r, v, m):
        out = []
        if r is not None:
            out.append(f'range {r:.1f} m')
        out.append(f'speed {v:.2f} m/s')
        if m is not None:
            out.append(f'mass {m:.2f} kg')
        return ', '.join(out)

    def dims(d):
        return (
            f'd_c {1000 * d["cavitator_diameter"]:.1f} mm, R {1000 * d["radius"]:.1f} mm, '
            f'L {d["length"]:.3f} m, L_cone {d["cone_length"]:.3f} m, '
            f'L_aft {d["aft_length"]:.3f} m, fin span {1000 * d["fin_span"]:.0f} mm at '
            f'x {d["fin_root_x"]:.3f} m'
        )

    axs[0, 0].set_title(
        f'nominal: {parts(nom_range, nom["speed"], nom_mass)}\n{dims(nom)}\n'
        f'{_trim_text(cav_nom, trim_nom)}',
        fontsize=9.5,
    )
    change = ''
    if rng is not None and nom_range:
        change = f' ({100 * (rng - nom_range) / nom_range:+.1f} % range)'
    axs[1, 0].set_title(
        f'optimal ({case.name}): {parts(rng, opt["speed"], mass)}{change}\n{dims(opt)}\n'
        f'{_trim_text(cav_opt, trim_opt)}',
        fontsize=9.5,
    )
    for ax in axs[:, 0]:
        ax.axhline(0.0, color='0.6', lw=0.5, ls='-.')
        ax.set_xlim(*xlim)
        ax.set_ylabel('up, body axes (m)')
        ax.legend(loc='upper left', fontsize=7.5, ncol=2)
    for ax in axs.ravel():
        ax.set_aspect('equal')
        ax.set_ylim(-top, top)
        ax.grid(alpha=0.25)
    for ax in axs[:, 1]:
        ax.set_xlim(-_SECTION_WIDTH * top, _SECTION_WIDTH * top)
    axs[1, 0].set_xlabel('x aft of the nose (m)')
    if path is not None:
        save_figure(fig, path, dpi=110)
    return fig, data


def write_plots(cases_sql, out_dir=None):
    """
    Write ``history.png`` and ``configuration.png`` of a recorder file.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file.
    out_dir : str, Path or None
        Output directory (created); default the directory of the recorder file.

    Returns
    -------
    list of Path
        The two files written.
    """
    cases_sql = Path(cases_sql)
    out = Path(out_dir) if out_dir is not None else cases_sql.parent
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / 'history.png', out / 'configuration.png']
    plot_history(cases_sql, paths[0])
    plot_configuration(cases_sql, paths[1])
    return paths
