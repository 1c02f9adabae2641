"""
Plots of a study from its recorder file: the optimization history and the vehicle, to scale.

`plot_history` draws the reference's Figs. 10 to 12 (objective, normalized constraints and
normalized design variables against the driver iteration) from ``cases.sql`` alone: the bounds,
equality targets and scaling of every constraint and design variable come from the metadata the
`om.SqliteRecorder` stores (``CaseReader.problem_metadata['variables']`` for the responses,
``['design_vars']`` for the design variables, all bounds unscaled). `plot_configuration` draws the
nominal vehicle against the last successful recorded design in side view.
"""

import json
from pathlib import Path

import numpy as np

from scmdao.core.recording import case_stage, driver_cases
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.geometry.mass import mass_properties

#: Bounds at or beyond this magnitude mean "no bound" (OpenMDAO stores INF_BOUND = 1e30).
_NO_BOUND = 1e29
#: Linear range of the symmetric-log axis of the constraint panel.
_LINTHRESH = 1e-6
_STAGE_COLORS = ['#4c72b0', '#55a868', '#8172b3', '#ccb974', '#64b5cd', '#937860', '#8c8c8c']
_LINESTYLES = ['-', '--', '-.', ':']


def _entries(meta, key, size):
    """A bound of the metadata as a float array of ``size`` (NaN where there is none)."""
    v = meta.get(key)
    if v is None:
        return np.full(size, np.nan)
    a = np.broadcast_to(np.asarray(v, dtype=float).ravel(), (size,)).copy()
    a[np.abs(a) >= _NO_BOUND] = np.nan
    return a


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
        ``n_failed``; ``objective_name``, ``objective_units`` and ``objective`` (N,), NaN at
        failed cases; ``constraints`` label -> (N,) normalized violation ``g`` (feasible where
        ``g <= 0``; an equality gives ``|v - equals| / scale``, an inequality
        ``max(lower - v, v - upper) / scale``, the scale being the constraint's driver scaling
        ``1 / |total_scaler|``), NaN at failed cases, with ``constraint_relations`` label ->
        text of its bound and ``constraint_names`` label -> response name; ``design`` label ->
        (N,) normalized design variable ``(x - lower) / (upper - lower)``, NaN at failed cases,
        and ``failed_design`` label -> (n_failed,) the normalized design each failed case tried
        (a failed case's design variables are those of the attempted point; its outputs are
        not); ``design_names`` label -> design-variable name.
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
    g, relations, con_names = {}, {}, {}
    for name, meta in con_meta.items():
        size = int(meta.get('size') or np.size(cons[0].get(name, 1)))
        eq = _entries(meta, 'equals', size)
        lo, hi = _entries(meta, 'lower', size), _entries(meta, 'upper', size)
        sc = meta.get('total_scaler')
        sc = np.ones(size) if sc is None else np.abs(np.broadcast_to(np.ravel(sc), (size,)))
        vals = np.full((n, size), np.nan)
        for k, cv in enumerate(cons):
            if success[k] and name in cv:
                vals[k] = _flat(cv[name], meta)[:size]
        for i in range(size):
            v = vals[:, i]
            if np.isfinite(eq[i]):
                gi, rel = np.abs(v - eq[i]), f'= {_num(eq[i])}'
            elif np.isfinite(lo[i]) and np.isfinite(hi[i]):
                gi, rel = np.maximum(lo[i] - v, v - hi[i]), f'in [{_num(lo[i])}, {_num(hi[i])}]'
            elif np.isfinite(hi[i]):
                gi, rel = v - hi[i], f'<= {_num(hi[i])}'
            elif np.isfinite(lo[i]):
                gi, rel = lo[i] - v, f'>= {_num(lo[i])}'
            else:
                continue
            scale = 1.0 / sc[i] if sc[i] > 0 else 1.0
            label = _label(name, i, size)
            g[label] = gi / scale
            relations[label] = f'{rel}, /{_num(scale)}' if scale != 1.0 else rel
            con_names[label] = name
    out.update({'constraints': g, 'constraint_relations': relations, 'constraint_names': con_names})

    # design variables: (x - lower) / (upper - lower)
    dvs = [c.get_design_vars(scaled=False) for c in cases]
    design, failed_design, dv_names = {}, {}, {}
    for meta in pm.get('design_vars', {}).values():
        name = meta['name']
        size = int(meta.get('size') or np.size(dvs[0].get(name, 1)))
        lo, hi = _entries(meta, 'lower', size), _entries(meta, 'upper', size)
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
    out.update({'design': design, 'failed_design': failed_design, 'design_names': dv_names})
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


def _mark_failures(ax, it, label=True):
    """Red crosses along the bottom of a panel at the failed cases."""
    if it.size == 0:
        return
    ax.plot(
        it,
        np.full(it.size, 0.03),
        'x',
        color='red',
        ms=7,
        mew=1.8,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=f'failed analysis ({it.size})' if label else None,
        zorder=5,
    )


def plot_history(cases_sql, path=None):
    """
    Plot the optimization history of a recorder file (the reference's Figs. 10 to 12).

    Three panels against the driver iteration (the recorded driver cases ordered by the
    recorder's counter): (a) the objective; (b) every constraint entry as a normalized violation
    ``g`` (feasible where ``g <= 0``; see `history_data`) on a symmetric-log axis, linear within
    1e-6; (c) every design-variable entry normalized by its bounds to [0, 1]. Cases whose
    ``success`` is 0 (failed analyses) are red crosses: along the bottom of panels (a) and (b),
    where the recorded outputs are not those of the failed point, and at the attempted design in
    panel (c). Stages named by a case-name prefix (``search_rank0:...|7``) are shaded and
    labelled.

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
    it, failed = data['iteration'], data['failed']
    fig, axs = plt.subplots(3, 1, figsize=(14, 13), sharex=True, layout='constrained')
    plt.close(fig)  # the caller owns the figure; pyplot keeps no reference

    # stage shading
    runs = _stage_runs(data['stages'])
    staged = any(s for s, _, _ in runs)
    if staged:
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

    # (a) objective
    ax = axs[0]
    name, units = data['objective_name'], data['objective_units']
    ax.plot(it, data['objective'], '.-', color='k', lw=1.2, ms=4, label=name)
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
        f'(a) objective{"; stages shaded" if staged else ""}   [{Path(cases_sql).name}: '
        f'{it.size} driver cases, {data["n_failed"]} failed]',
        fontsize=10,
        pad=16 if staged else 6,
    )
    ax.grid(alpha=0.3)
    ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=8)

    # (b) constraints
    ax = axs[1]
    ax.axhspan(_LINTHRESH, 1e6, color='red', alpha=0.05, lw=0, zorder=0)
    ax.axhline(0.0, color='k', lw=0.8)
    styles = _styles(list(data['constraints']), data['constraint_names'])
    for lb, gv in data['constraints'].items():
        color, ls = styles[lb]
        ax.plot(it, gv, ls, color=color, lw=1.1, label=f'{lb} {data["constraint_relations"][lb]}')
    _mark_failures(ax, failed)
    ax.set_yscale('symlog', linthresh=_LINTHRESH)
    finite = np.concatenate([v[np.isfinite(v)] for v in data['constraints'].values()] + [[0.0]])
    top = max(10.0 * _LINTHRESH, 2.0 * finite.max())
    bottom = min(-10.0 * _LINTHRESH, 2.0 * finite.min())
    ax.set_ylim(bottom, top)
    ax.set_ylabel('normalized violation g\n(feasible g <= 0; symlog, linear |g| < 1e-6)')
    ax.set_title(
        '(b) constraints: g = max(lower - v, v - upper) / scale, equalities |v - target| / scale '
        '(red band: infeasible)',
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ncol = 1 if len(data['constraints']) <= 18 else 2
    ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=6.5, ncol=ncol)

    # (c) design variables
    ax = axs[2]
    styles = _styles(list(data['design']), data['design_names'])
    for lb, x in data['design'].items():
        color, ls = styles[lb]
        ax.plot(it, x, ls, color=color, lw=1.1, label=lb)
        if failed.size:
            ax.plot(failed, data['failed_design'][lb], 'x', color='red', ms=6, mew=1.5)
    if failed.size:
        ax.plot([], [], 'x', color='red', ms=6, mew=1.5, label='failed analysis (attempted x)')
    ax.axhline(0.0, color='k', lw=0.6)
    ax.axhline(1.0, color='k', lw=0.6)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel('(x - lower) / (upper - lower)')
    ax.set_xlabel('driver iteration (recorded driver case, in recorder order)')
    ax.set_title('(c) design variables, normalized by their bounds', fontsize=10)
    ax.grid(alpha=0.3)
    ncol = 1 if len(data['design']) <= 18 else 2
    ax.legend(loc='center left', bbox_to_anchor=(1.005, 0.5), fontsize=6.5, ncol=ncol)
    ax.set_xlim(-0.5, it[-1] + 0.5)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig, data


# ------------------------------------------------------------------------------------------
# configuration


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


def _recorded(case, name):
    try:
        return float(np.ravel(case.get_val(name))[0])
    except (KeyError, RuntimeError, ValueError):
        return None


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


def _draw_vehicle(ax, d, color, label=None, fill=True, lw=1.4, ls='-'):
    from matplotlib.patches import Rectangle

    x, r = _outline(d)
    xs = np.concatenate([x, x[::-1]])
    rs = np.concatenate([r, -r[::-1]])
    if fill:
        ax.fill(xs, rs, color=color, alpha=0.25, lw=0)
    ax.plot(xs, rs, color=color, lw=lw, ls=ls, label=label)
    ax.plot(
        [0.0, 0.0],
        [-d['cavitator_diameter'] / 2, d['cavitator_diameter'] / 2],
        color='k' if fill else color,
        lw=2.5 * lw,
        ls=ls,
        solid_capstyle='butt',
        label=None if not fill else f'{label} cavitator',
    )
    rf = _body_radius(d, d['fin_root_x'])
    x0 = d['fin_root_x'] - d['fin_chord'] / 2
    for y0 in (rf, -rf - d['fin_span']):
        ax.add_patch(
            Rectangle(
                (x0, y0),
                d['fin_chord'],
                d['fin_span'],
                facecolor=color if fill else 'none',
                alpha=0.45 if fill else 1.0,
                edgecolor=color,
                lw=lw,
                ls=ls,
            )
        )


def _nominal_range(cases_sql):
    """The nominal range of a study's ``summary.json`` next to the recorder file, if any."""
    p = Path(cases_sql).with_name('summary.json')
    try:
        return json.loads(p.read_text())['nominal']['range_m']
    except (OSError, ValueError, KeyError, TypeError):
        return None


def plot_configuration(cases_sql, path=None):
    """
    Draw the nominal vehicle and the optimal one of a recorder file, to scale in side view.

    The optimal design is that of the last successful driver case: its design variables, and
    for the names that are not design variables the values recorded in that case (the fixed
    parameters), else the nominal ones. Each vehicle is the frustum nose cone (``nose_radius``
    to ``radius`` over ``cone_length``), the cylinder, the aft tube (``aft_radius`` over
    ``aft_length``), the cavitator disk (a bar of height ``cavitator_diameter`` at x = 0) and the
    fins (``fin_span`` by ``fin_chord``, centred on ``fin_root_x``, above and below the body).
    Both panels have the same scale and equal aspect; the optimal panel repeats the nominal
    outline dashed.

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
        ``nominal`` and ``optimal`` designs (name -> SI value), ``source`` (name -> where the
        optimal value came from: 'design variable', 'recorded' or 'nominal'), ``case_name``,
        ``range`` (the case's objective), ``speed``, ``mass`` (recorded, or None) and the
        nominal ``nominal_range`` (from a ``summary.json`` next to the file, or None) and
        ``nominal_mass`` (mass model).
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
    }

    top = max(_body_radius(d, d['fin_root_x']) + d['fin_span'] for d in (nom, opt))
    top = max(top, max(d['cavitator_diameter'] / 2 for d in (nom, opt))) * 1.15
    xmax = max(nom['length'], opt['length'])
    xlim = (-0.06 * xmax, 1.04 * xmax)
    # size the figure so that the equal-aspect panels fill it
    panel_h = 11.5 * (2.0 * top) / (xlim[1] - xlim[0])
    fig, axs = plt.subplots(
        2, 1, figsize=(13, 2 * panel_h + 1.9), sharex=True, sharey=True, layout='constrained'
    )
    plt.close(fig)
    _draw_vehicle(axs[0], nom, 'tab:blue', label='nominal')
    _draw_vehicle(axs[1], nom, 'tab:blue', label='nominal (outline)', fill=False, lw=0.9, ls='--')
    _draw_vehicle(axs[1], opt, 'tab:orange', label='optimal')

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

    axs[0].set_title(
        f'nominal: {parts(nom_range, nom["speed"], nom_mass)}\n{dims(nom)}', fontsize=10
    )
    change = ''
    if rng is not None and nom_range:
        change = f' ({100 * (rng - nom_range) / nom_range:+.1f} % range)'
    axs[1].set_title(
        f'optimal ({case.name}): {parts(rng, opt["speed"], mass)}{change}\n{dims(opt)}',
        fontsize=10,
    )
    for ax in axs:
        ax.axhline(0.0, color='0.6', lw=0.5, ls='-.')
        ax.set_aspect('equal')
        ax.set_xlim(*xlim)
        ax.set_ylim(-top, top)
        ax.set_ylabel('radial (m)')
        ax.grid(alpha=0.25)
        ax.legend(loc='upper left', fontsize=8)
    axs[1].set_xlabel('x aft of the nose (m)')
    if path is not None:
        fig.savefig(path, dpi=110)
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
