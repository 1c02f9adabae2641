"""Saving and plotting a maneuver: ``maneuver.json`` and ``maneuver.png``."""

import json

import numpy as np

from scmdao.dynamics.states import CONTROLS, STATES


def result_to_dict(result):
    """
    A JSON-ready description of a maneuver, with names and units.

    Parameters
    ----------
    result : ManeuverResult
        The maneuver.

    Returns
    -------
    dict
        ``success``, ``status``, ``time_s``, ``iterations``, ``solve_time_s``, ``t_s`` (node
        times), ``states`` and ``controls`` (name -> {units, values}; controls are per interval),
        ``path_t_s`` and ``margins`` (name -> values at the path points), ``limits`` (each
        documented limit, the extreme value reached and its multiplier), the trim residual norms
        and ``sensitivity`` (dT/dp, s per SI unit).
    """
    r = result
    return {
        'success': r.success,
        'status': r.status,
        'time_s': r.time,
        'iterations': r.iterations,
        'solve_time_s': r.solve_time,
        't_s': r.t.tolist(),
        'states': {
            k: {
                'units': STATES[k][0],
                'description': STATES[k][1],
                'values': np.asarray(v).tolist(),
            }
            for k, v in r.states.items()
        },
        'controls': {
            k: {
                'units': CONTROLS[k][0],
                'description': CONTROLS[k][1],
                'values': np.asarray(v).tolist(),
            }
            for k, v in r.controls.items()
        },
        'start_controls': {k: float(v) for k, v in r.start_controls.items()},
        'end_controls': {k: float(v) for k, v in r.end_controls.items()},
        'path_t_s': r.path_t.tolist(),
        'margins': {k: np.asarray(v).tolist() for k, v in r.margins.items()},
        'limits': r.limits,
        'trim_residual_norm': {'start': r.trim_residual_norm[0], 'end': r.trim_residual_norm[1]},
        'sensitivity': r.sensitivity,
    }


def save_result(result, path):
    """Write `result_to_dict` of a maneuver to a JSON file."""
    with open(path, 'w') as f:
        json.dump(result_to_dict(result), f, indent=1)


def plot_maneuver(result, path=None, title=None):
    """
    Plot a maneuver: controls, attitude and rates, heading, ground track, fins and planing.

    Parameters
    ----------
    result : ManeuverResult
        The maneuver.
    path : str, Path or None
        Write the figure there (PNG) when given.
    title : str or None
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    r = result
    t, tp = r.t, r.path_t
    tu = np.repeat(t, 2)[1:-1]  # piecewise-constant controls as steps

    def steps(v):
        return np.repeat(np.asarray(v), 2)

    fig, axs = plt.subplots(3, 3, figsize=(14, 10))
    ax = axs[0, 0]
    ax.plot(tu, steps(r.controls['thrust']) / 1e3, 'k')
    ax.set_ylabel('thrust (kN)')
    ax = axs[0, 1]
    ax.plot(tu, np.rad2deg(steps(r.controls['cavitator_angle'])), label='cavitator')
    for i in range(1, 5):
        ax.plot(tu, np.rad2deg(steps(r.controls[f'fin_angle_{i}'])), label=f'fin {i}', lw=1)
    ax.set_ylabel('deflection (deg)')
    ax.legend(fontsize=7, ncol=2)
    ax = axs[0, 2]
    for k in ('roll', 'pitch'):
        ax.plot(t, np.rad2deg(r.states[k]), label=k)
    ax.set_ylabel('attitude (deg)')
    ax.legend(fontsize=8)
    ax = axs[1, 0]
    for k in ('p', 'q', 'r'):
        ax.plot(t, np.rad2deg(r.states[k]), label=k, lw=1)
    ax.set_ylabel('body rates (deg/s)')
    ax.legend(fontsize=8)
    ax = axs[1, 1]
    ax.plot(t, np.rad2deg(r.states['yaw']), 'k')
    ax.set_ylabel('heading (deg)')
    ax = axs[1, 2]
    ax.plot(r.states['y'], r.states['x'], 'k.-')
    ax.set_xlabel('i2, to port (m)')
    ax.set_ylabel('i1 (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.invert_xaxis()
    ax.set_title('ground track', fontsize=9)
    ax = axs[2, 0]
    for i in range(4):
        ax.plot(tp, 1000 * r.margins['fin_immersion'][i], label=f'fin {i + 1}', lw=1)
    ax.axhline(0.0, color='r', lw=0.8)
    ax.set_ylabel('fin immersion (mm), >= 0')
    ax.legend(fontsize=7)
    ax = axs[2, 1]
    ax.plot(tp, 1000 * r.margins['planing_depth'], 'k', label='h_p')
    lim = 1000 * (r.margins['planing_depth'] - r.margins['planing_margin'])
    ax.plot(tp, lim, 'r--', lw=0.8, label='limit 0.3 R_veh')
    ax.set_ylabel('planing depth (mm)')
    ax.legend(fontsize=7)
    ax = axs[2, 2]
    speed = np.sqrt(r.states['u'] ** 2 + r.states['v'] ** 2 + r.states['w'] ** 2)
    ax.plot(t, speed, 'k', label='speed (m/s)')
    ax2 = ax.twinx()
    ax2.plot(t, r.states['z'], 'b', lw=1)
    ax2.set_ylabel('z, up (m)', color='b')
    ax.set_ylabel('speed (m/s)')
    for a in axs.ravel():
        a.grid(alpha=0.3)
    for a in axs[2]:
        a.set_xlabel('t (s)')
    fig.suptitle(title or f'minimum-time heading change: T = {r.time:.3f} s ({r.status})')
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
