"""
The nominal and the optimal vehicle of a study, to scale, each in its steady cavity at level trim.

`plot_configuration` only draws: what it draws that is computed (the trims, the cavities, the
environment) the study stored in ``summary.json`` (`scmdao.problem.figure_data`).
"""

import numpy as np

from scmdao.core.output import save_figure
from scmdao.problem.figure_data import side_view_limits, stored_figures

#: Colours of the cavity (outline, fill) and of the fin spans outside it.
_CAVITY_COLOR, _CAVITY_FILL, _WET_COLOR = '#138d90', '#d3eef0', '#c0392b'
#: Width of the section panel over its height.
_SECTION_WIDTH = 1.3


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


def plot_configuration(cases_sql, path=None, stored=None):
    """
    Draw the nominal vehicle and the optimal one of a study in their cavities, to scale.

    The optimal design is that of the last successful driver case: its design variables, and
    for the names that are not design variables the values recorded in that case (the fixed
    parameters), else the nominal ones. Each vehicle is drawn in side view (the body-axis
    b1-b3 plane: the frustum nose cone, ``nose_radius`` to ``radius`` over ``cone_length``, the
    cylinder, the aft tube, ``aft_radius`` over ``aft_length``, the cavitator disk, a bar of
    height ``cavitator_diameter`` at x = 0, and the fins up and down, ``fin_span`` by
    ``fin_chord`` centred on ``fin_root_x`` and rooted at ``radius``) and in section at the fins
    seen from aft (all four fins), inside its steady cavity at level trim
    (`scmdao.problem.figure_data.cavity_at_trim`): the trim the case recorded for the optimal
    design, the lowest-thrust trim (`scmdao.trim.solve.trim`) for the nominal one or a recorder
    without trim unknowns. The part of each fin's span outside the cavity (its immersion d_F,
    S23) is drawn in red, and the immersions are given in the panel title. The environment and
    model options are the study's. The side views share one scale with equal aspect; the optimal
    one repeats the nominal outline dashed. All of it is read from the figure data the study
    stored (`scmdao.problem.figure_data.figure_data`): nothing is computed here.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file of a study (``DIR/cases.sql``); its figure data is read from
        ``DIR/summary.json``.
    path : str, Path or None
        Write the figure there (PNG) when given.
    stored : dict or None
        The figure data as `scmdao.problem.figure_data.stored_figures` returns it, when already
        read.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure: side view and section of the nominal vehicle (axes 0 and 1), then of the
        optimal one (axes 2 and 3).
    data : dict
        ``nominal`` and ``optimal`` designs (name -> SI value), ``source`` (name -> where the
        optimal value came from: 'design variable', 'recorded' or 'nominal'), ``case_name``,
        ``range`` (the case's objective), ``speed``, ``mass`` (recorded, or None), the nominal
        ``nominal_range`` (the summary's, or None) and ``nominal_mass`` (mass model);
        ``nominal_cavity`` and ``optimal_cavity`` (what `cavity_at_trim` returns),
        ``nominal_trim`` and ``optimal_trim`` (where each trim came from: 'recorded', 'solved',
        'solved, infeasible' or 'no trim') and the ``environment`` (its fields).

    Raises
    ------
    InputError
        If the folder holds no figure data (`scmdao.problem.figure_data.stored_figures`).
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    stored = stored_figures(cases_sql) if stored is None else stored
    fd = stored['figures']
    nom, opt = fd['nominal']['design'], fd['optimal']['design']
    cav_nom, cav_opt = fd['nominal']['cavity'], fd['optimal']['cavity']
    trim_nom, trim_opt = fd['nominal']['trim'], fd['optimal']['trim']
    rng, mass, nom_mass = fd['range'], fd['mass'], fd['nominal_mass']
    nom_range = stored['nominal_range']
    xlim = side_view_limits(nom, opt)
    data = {
        'nominal': nom,
        'optimal': opt,
        'source': fd['source'],
        'case_name': fd['case_name'],
        'range': rng,
        'speed': opt['speed'],
        'mass': mass,
        'nominal_range': nom_range,
        'nominal_mass': nom_mass,
        'nominal_cavity': cav_nom,
        'optimal_cavity': cav_opt,
        'nominal_trim': trim_nom,
        'optimal_trim': trim_opt,
        'environment': fd['environment'],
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
        f'optimal ({fd["case_name"]}): {parts(rng, opt["speed"], mass)}{change}\n{dims(opt)}\n'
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
