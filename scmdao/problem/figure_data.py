"""
What a study's figures draw that is computed: worked out once, at the end of the study.

`figure_data` reads the finished recorder file and computes what ``configuration.png`` draws: the
nominal and the optimal vehicle (the last successful driver case), the level trim of each (the
trim the case recorded; the lowest-thrust trim, solved, for the nominal one), the steady cavity
around each in that trim (`cavity_at_trim`), in the study's own environment and model options.
The study stores the dict under ``figures`` in ``summary.json``; the plots
(`scmdao.problem.plots`) read it back with `stored_figures` and only draw, so that a figure
re-made later (``scmdao plot DIR/cases.sql``) is the run's, to the byte. ``history.png`` needs
nothing computed: it is drawn from the recorder file alone.
"""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from scmdao.config import registry
from scmdao.config.environment import DEFAULT_ENVIRONMENT
from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.core.errors import InputError
from scmdao.core.recording import driver_cases
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.geometry.mass import mass_properties
from scmdao.trim.residuals import TRIM_INDEX, TRIM_SLICES, TRIM_UNKNOWNS

#: The key of ``summary.json`` that holds the figure data.
FIGURES_KEY = 'figures'
#: The arrays of a cavity (`cavity_at_trim`) besides its ``offset``, which is stored by column
#: (the b2 list, then the b3 list).
_ARRAYS = ('x', 'radius', 'fin_immersion')


def side_view_limits(nominal, optimal):
    """
    The abscissa range of the side views: both vehicles and a margin (the cavities reach it).

    Parameters
    ----------
    nominal, optimal : Mapping
        The two designs (``length``, m).

    Returns
    -------
    tuple of float
        ``(x_min, x_max)`` (m).
    """
    xmax = max(nominal['length'], optimal['length'])
    return -0.06 * xmax, 1.04 * xmax


def figure_data(cases_sql, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS):
    """
    The figure data of a finished study, JSON-serialisable (the ``figures`` of its summary).

    A plot never costs the summary: any error is returned as ``{'error': ...}``, which the plots
    then report.

    Parameters
    ----------
    cases_sql : str or Path
        The study's recorder file (``DIR/cases.sql``, or the stem of per-rank files).
    env : Environment
        The study's environment.
    opts : ModelOptions
        The study's model options.

    Returns
    -------
    dict
        ``environment`` (its fields); ``case_name`` of the optimal case (the last successful
        driver case, the last case if none succeeded); ``source`` (name -> where the optimal
        value came from: 'design variable', 'recorded' or 'nominal'); ``range`` (the case's
        objective) and ``mass`` (recorded), or None; ``nominal_mass`` (mass model); and
        ``nominal`` and ``optimal``, each with ``design`` (name -> SI value), ``trim`` (where the
        level trim came from: 'recorded', 'solved', 'solved, infeasible' or 'no trim'),
        ``unknowns`` (trim unknown -> value, None without a trim) and ``cavity``
        (`cavity_at_trim`, its arrays as lists).
    """
    try:
        return _configuration(cases_sql, env, opts)
    except Exception as err:
        return {'error': f'{type(err).__name__}: {err}'}


def _configuration(cases_sql, env, opts):
    _, cases = driver_cases(cases_sql)
    case = _optimal_case(cases)
    opt, source = _case_design(case)
    nom = {k: float(v) for k, v in nominal_design().items()}
    objs = case.get_objectives(scaled=False)
    rng = float(np.ravel(objs['range'])[0]) if 'range' in objs else _recorded(case, 'range')
    x_end = side_view_limits(nom, opt)[1]
    z_opt, trim_opt = _level_trim(opt, case, env, opts)
    if opt == nom and z_opt is not None:
        z_nom, trim_nom = z_opt, trim_opt
    else:
        z_nom, trim_nom = _level_trim(nom, None, env, opts)
    vehicles = {}
    for key, design, z, how in (
        ('nominal', nom, z_nom, trim_nom),
        ('optimal', opt, z_opt, trim_opt),
    ):
        vehicles[key] = {
            'design': design,
            'trim': how,
            'unknowns': None if z is None else dict(zip(TRIM_UNKNOWNS, map(float, z), strict=True)),
            'cavity': _cavity_json(cavity_at_trim(design, z, env, opts, x_end=x_end)),
        }
    return {
        'environment': asdict(env),
        'case_name': case.name,
        'source': source,
        'range': rng,
        'mass': _recorded(case, 'mass'),
        'nominal_mass': float(mass_properties(nom).mass),
        **vehicles,
    }


def stored_figures(cases_sql):
    """
    The figure data a study stored beside its recorder file, as `figure_data` returned it.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file; the data is read from ``summary.json`` in its folder.

    Returns
    -------
    dict
        ``figures``: the figure data, its cavities' lists as arrays again (``offset`` (m, 2));
        ``nominal_range``: the summary's nominal range (m), or None.

    Raises
    ------
    InputError
        If the folder holds no summary with figure data (a study of an older scmdao, a
        recorder of another program), or the study could not compute it.
    """
    path = Path(cases_sql).with_name('summary.json')
    try:
        summary = json.loads(path.read_text(encoding='utf-8'))
    except (OSError, ValueError) as err:
        raise InputError(
            f'plot: no figure data for {str(cases_sql)!r}: {path.name} beside it cannot be read '
            f'({type(err).__name__}); allowed: the recorder of a study beside its summary (re-run '
            f'the study to make its plots)'
        ) from None
    figures = summary.get(FIGURES_KEY) if isinstance(summary, dict) else None
    if not isinstance(figures, dict):
        raise InputError(
            f'plot: {str(path)!r} holds no figure data (written by an older scmdao); re-run the '
            f'study to make its plots'
        )
    if 'error' in figures:
        raise InputError(f'plot: the study could not compute its figure data: {figures["error"]}')
    figures = dict(figures)
    for key in ('nominal', 'optimal'):
        figures[key] = {**figures[key], 'cavity': _cavity_arrays(figures[key]['cavity'])}
    nominal = summary.get('nominal')
    nominal_range = nominal.get('range_m') if isinstance(nominal, dict) else None
    return {'figures': figures, 'nominal_range': nominal_range}


def _cavity_json(cav):
    """A cavity of `cavity_at_trim` in plain floats and lists."""
    out = {}
    for k, v in cav.items():
        if k == 'offset':
            out[k] = [[float(e) for e in col] for col in np.asarray(v).T]
        elif k in (*_ARRAYS, 'fin_offset'):
            out[k] = [float(e) for e in v]
        else:
            out[k] = float(v)
    return out


def _cavity_arrays(cav):
    """A stored cavity as `cavity_at_trim` returns it."""
    out = {k: np.asarray(v, dtype=float) if k in _ARRAYS else v for k, v in cav.items()}
    out['offset'] = np.asarray(cav['offset'], dtype=float).T
    if 'fin_offset' in out:
        out['fin_offset'] = tuple(out['fin_offset'])
    return out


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


def _recorded_trim(case, group=registry.LEVEL_TRIM):
    """The trim unknowns a case recorded for a trim group (`registry.TRIM_UNKNOWNS`), or None."""
    parts = [_recorded(case, f'{group}.{q.name}', q.shape) for q in registry.TRIM_UNKNOWNS]
    if any(p is None for p in parts):
        return None
    z = np.concatenate(parts)
    # a trim needs a finite state moving forward (a recorder of some other model may not hold one)
    return z if np.all(np.isfinite(z)) and z[TRIM_INDEX['u']] > 0.0 else None


def _level_trim(design, case, env, opts):
    """
    The level trim of a design: the one the case recorded, else the lowest-thrust trim.

    Returns the trim unknowns (or None when no trim converges) and where they came from.
    """
    z = _recorded_trim(case) if case is not None else None
    if z is not None:
        return z, 'recorded'
    from scmdao.trim.solve import feasible_or_unconstrained_trim

    try:
        r = feasible_or_unconstrained_trim(design, env=env, opts=opts)
    except ValueError:
        return None, 'no trim'
    if not r.success:
        return None, 'no trim'
    return np.asarray(r.vector, dtype=float), 'solved' if r.feasible else 'solved, infeasible'


def cavity_at_trim(
    design, unknowns, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS, n=400, x_end=None
):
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
        The trim unknowns (`scmdao.trim.residuals.TRIM_UNKNOWNS` order); None draws the cavity of
        straight flight at zero incidence (no offset), with no fin values.
    env : Environment
        The environment.
    opts : ModelOptions
        The model options.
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
        atan2(w, u) (rad), ``fin_radius`` and ``fin_offset`` (the section at the fins),
        ``fin_immersion`` (4, m: span outside the cavity, fins up, starboard, down, port),
        ``afterbody_radius``, ``cavity_clearance`` and ``planing_depth`` (m).
    """
    from scmdao.cavity.cavity import cavitation_number, section_radius
    from scmdao.cavity.memory import section_offset
    from scmdao.dynamics.kinematics import rotation_matrix
    from scmdao.dynamics.loads import loads
    from scmdao.dynamics.vehicle import Vehicle
    from scmdao.trim.residuals import trim_control, trim_state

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
        'incidence': float(np.arctan2(z[TRIM_INDEX['w']], z[TRIM_INDEX['u']])),
        'fin_radius': float(ld['cavity_radius_fin']),
        'fin_offset': tuple(float(e) for e in ld['cavity_offset_fin']),
        'fin_immersion': np.array([float(d) for d in ld['fin_immersion']]),
        'afterbody_radius': float(ld['cavity_radius_afterbody']),
        'cavity_clearance': float(ld['cavity_clearance']),
        'planing_depth': float(ld['planing_depth']),
    }
