"""
Design-space map of straight level flight over two design variables (the reference's Fig. 5).

At every grid point the lowest-thrust level trim is solved with the residuals and the control
limits only, so that the configurational constraints can be evaluated (and drawn as boundaries)
also where they are violated. A point whose trim does not converge is recorded as failed with
the reason; the map goes on.
"""

import numpy as np

from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
from scmdao.geometry.design import make_design
from scmdao.geometry.mass import mass_properties
from scmdao.performance.breguet import breguet_range
from scmdao.trim.solve import trim

MAP_FIELDS = (
    'range',
    'thrust',
    'cavity_clearance',
    'fin_immersion_min',
    'planing_margin',
    'planing_depth',
    'converged',
    'feasible',
)


def level_flight_map(
    base_design, x_name, x_values, y_name, y_values, env, opts=DEFAULT_OPTIONS, progress=None
):
    """
    Evaluate range and configurational constraints of level flight over a grid.

    Parameters
    ----------
    base_design : Mapping
        Values of the design variables that are not mapped.
    x_name, y_name : str
        The two mapped design variables (e.g. ``cavitator_diameter`` and ``speed``).
    x_values, y_values : array_like
        Grid values.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    progress : callable or None
        Called as ``progress(done, total)`` after each point.

    Returns
    -------
    dict
        Arrays of shape (len(y_values), len(x_values)) for every name in `MAP_FIELDS`, the grid
        vectors under ``x``/``y`` with their names, and ``errors`` (list of (i, j, message)).
    """
    xv, yv = np.asarray(x_values, float), np.asarray(y_values, float)
    shape = (yv.size, xv.size)
    out = {k: np.full(shape, np.nan) for k in MAP_FIELDS}
    out['converged'] = np.zeros(shape, bool)
    out['feasible'] = np.zeros(shape, bool)
    errors = []
    total, done = xv.size * yv.size, 0
    for i, y in enumerate(yv):
        guess = None
        for j, x in enumerate(xv):
            values = dict(base_design)
            values[x_name], values[y_name] = float(x), float(y)
            try:
                d = make_design(values)
                r = trim(
                    d, env=env, opts=opts, constrained=False, guess=guess, raise_on_failure=False
                )
                if not r.success and guess is not None:
                    r = trim(d, env=env, opts=opts, constrained=False, raise_on_failure=False)
            except ValueError as err:
                errors.append((i, j, str(err)))
            else:
                if r.success:
                    guess = r.vector
                    c = r.constraints
                    out['thrust'][i, j] = r.thrust
                    out['range'][i, j] = breguet_range(d.speed, mass_properties(d).mass, r.thrust)
                    out['cavity_clearance'][i, j] = c['cavity_clearance']
                    out['fin_immersion_min'][i, j] = min(
                        c[f'fin_immersion_{k}'] for k in range(1, 5)
                    )
                    out['planing_margin'][i, j] = c['planing_margin']
                    out['planing_depth'][i, j] = c['planing_depth']
                    out['converged'][i, j] = True
                    out['feasible'][i, j] = r.feasible
                else:
                    errors.append((i, j, f'trim did not converge: IPOPT {r.status}'))
            done += 1
            if progress is not None:
                progress(done, total)
    out.update({'x': xv, 'y': yv, 'x_name': x_name, 'y_name': y_name, 'errors': errors})
    return out


def plot_level_flight_map(data, path=None, optimum=None):
    """
    Plot a level-flight map: range contours, configurational boundaries, failed points.

    Parameters
    ----------
    data : dict
        Output of `level_flight_map`.
    path : str or Path or None
        Write the figure there (PNG) when given.
    optimum : tuple or None
        (x, y) of a point to mark (e.g. the A1 optimum).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    x, y = data['x'], data['y']
    xs = x * 1000.0 if data['x_name'] == 'cavitator_diameter' else x
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    rng = np.ma.masked_invalid(data['range'])
    cs = ax.contourf(xs, y, rng, levels=20, cmap='viridis')
    fig.colorbar(cs, ax=ax, label='range D (m)')
    ax.contourf(
        xs,
        y,
        np.where(data['feasible'], np.nan, 1.0),
        levels=[0.5, 1.5],
        colors='none',
        hatches=['//'],
    )
    for key, color, label in (
        ('cavity_clearance', 'red', 'S22 R_veh = r_c (afterbody)'),
        ('fin_immersion_min', 'orange', 'S23 fin immersion = 0'),
        ('planing_margin', 'magenta', 'S25 h_p = 0.3 R_veh'),
    ):
        f = np.ma.masked_invalid(data[key])
        if np.nanmin(data[key]) < 0 < np.nanmax(data[key]):
            ax.contour(xs, y, f, levels=[0.0], colors=color, linewidths=2)
            ax.plot([], [], color=color, label=label)
    bad = ~data['converged']
    if bad.any():
        gx, gy = np.meshgrid(xs, y)
        ax.plot(gx[bad], gy[bad], 'kx', ms=5, label='trim failed')
    if optimum is not None:
        ox = optimum[0] * 1000.0 if data['x_name'] == 'cavitator_diameter' else optimum[0]
        ax.plot(ox, optimum[1], 'w*', ms=14, mec='k', label='optimum')
    ax.plot([], [], ' ', label='hatched: configurationally infeasible')
    ax.set_xlabel(
        'cavitator diameter d_c (mm)' if data['x_name'] == 'cavitator_diameter' else data['x_name']
    )
    ax.set_ylabel('speed V (m/s)' if data['y_name'] == 'speed' else data['y_name'])
    ax.set_title('Straight level flight: range and configurational limits')
    ax.legend(loc='upper right', fontsize=8, framealpha=0.8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
