"""
Post-optimal sensitivities of the optimal range to the limits of a study.

At a local optimum x* of ``max D(x)`` subject to the constraints ``c_k(x)`` within their bounds,
the gradient of the objective is a combination of the gradients of the active constraints and
design-variable bounds (the KKT conditions):

    grad D(x*) = sum_k mu_k grad c_k(x*) + sum_j nu_j e_j.

The multipliers are the sensitivities of the optimal range to the bounds (the envelope theorem):
``dD*/db_k = mu_k`` for the bound b_k of an active constraint, zero for an inactive one. For a
parameter q of the model that is not a bound (the turn's load factor), ``dD*/dq = -sum_k mu_k
dc_k/dq`` at fixed x.

The multipliers are computed here from the totals at the optimum (``Problem.compute_totals``,
unscaled) by least squares over the active set, whatever optimizer found the point, and the
relative KKT residual says how well the point satisfies the conditions. An equality constraint
(the trim residuals) is always active; an inequality or a bound is active within
`ACTIVE_TOL` of it, relative to its scale.
"""

import numpy as np
import openmdao.api as om
from openmdao.utils.mpi import MPI

from scmdao.config import registry
from scmdao.core.violation import bound_array, reference_scale

#: An inequality or bound counts as active within this fraction of its scale.
ACTIVE_TOL = 1e-6


def _constraint_value(prob, meta):
    value = np.asarray(prob.get_val(meta['source']), float).ravel()
    if meta.get('indices') is not None:
        value = value[meta['indices'].as_array()]
    return value


def multipliers(prob, active_tol=ACTIVE_TOL):
    """
    The KKT multipliers of every constraint entry at the problem's current point.

    Parameters
    ----------
    prob : om.Problem
        A problem at an optimum (after ``run_driver``), its objective the range to maximize (or
        any objective; the sign convention is that of maximizing the unscaled objective when its
        ``ref`` is negative, else minimizing).
    active_tol : float
        Activity tolerance, relative to each constraint's scale.

    Returns
    -------
    dict
        ``{'constraints': name -> ndarray of multipliers (0 where inactive; d objective* / d
        bound), 'kkt_residual': relative residual of the KKT conditions, 'active': names with
        an active entry}``.
    """
    model = prob.model
    ((obj_name, obj_meta),) = model.get_objectives().items()
    dvs, cons = model.get_design_vars(), model.get_constraints()
    of, wrt = [obj_name, *cons], list(dvs)
    totals = prob.compute_totals(of=of, wrt=wrt, return_format='flat_dict', driver_scaling=False)
    sizes = {n: int(np.asarray(prob.get_val(m['source'])).size) for n, m in dvs.items()}
    ref = obj_meta.get('ref')
    sign = -1.0 if ref is not None and np.all(np.asarray(ref) < 0) else 1.0

    def row(name):
        return np.hstack([np.atleast_2d(totals[name, w]) for w in wrt])

    grad = sign * -row(obj_name).ravel()  # maximize: the gradient of -(minimized objective)
    columns, labels = [], []
    out = {}
    for name, meta in cons.items():
        jac = row(name)
        value = _constraint_value(prob, meta)
        size = value.size
        out[name] = np.zeros(size)
        lo, hi, eq = (bound_array(meta.get(k), size) for k in ('lower', 'upper', 'equals'))
        scale = np.maximum(reference_scale(meta, size), 1e-12) * active_tol
        for k in range(size):
            if (
                np.isfinite(eq[k])
                or (np.isfinite(hi[k]) and abs(value[k] - hi[k]) <= scale[k])
                or (np.isfinite(lo[k]) and abs(value[k] - lo[k]) <= scale[k])
            ):
                columns.append(jac[k])
                labels.append((name, k, size))
    n_x = grad.size
    offset = 0
    for name, meta in dvs.items():
        x = np.asarray(prob.get_val(meta['source']), float).ravel()
        lo, hi = bound_array(meta.get('lower'), x.size), bound_array(meta.get('upper'), x.size)
        tol = active_tol * np.where(np.isfinite(hi - lo), np.abs(hi - lo), 1.0)
        for k in range(x.size):
            if (np.isfinite(lo[k]) and x[k] - lo[k] <= tol[k]) or (
                np.isfinite(hi[k]) and hi[k] - x[k] <= tol[k]
            ):
                e = np.zeros(n_x)
                e[offset + k] = 1.0
                columns.append(e)
                labels.append((None, None, None))
        offset += sizes[name]
    if columns:
        a = np.array(columns).T
        mu, *_ = np.linalg.lstsq(a, grad, rcond=None)
        residual = np.linalg.norm(a @ mu - grad) / max(np.linalg.norm(grad), 1e-300)
        for (name, k, _), m in zip(labels, mu):
            if name is not None:
                out[name][k] = m
    else:
        residual = 1.0 if np.linalg.norm(grad) > 0 else 0.0
    active = sorted({name for name, _, _ in labels if name is not None})
    return {'constraints': out, 'kkt_residual': float(residual), 'active': active}


def load_factor_sensitivity(prob, case, mult, step=1e-4):
    """
    dD*/dn of the turn's load factor: -sum_k mu_k dc_k/dn over the turn-trim constraints.

    The load factor is an option of the turn-trim group (it sets the turn rate), so dc/dn is a
    central difference of that group's outputs, evaluated alone at the optimum's inputs.

    Parameters
    ----------
    prob : om.Problem
        The problem at its optimum.
    case : Case
        Its case (a turn at ``case.turn_load_factor``).
    mult : dict
        `multipliers` of the problem.
    step : float
        Relative step in n.

    Returns
    -------
    float or None
        dD*/dn (m), or None without a turn.
    """
    from scmdao.problem.model import TrimGroup

    n = case.turn_load_factor
    if n is None:
        return None
    group = getattr(prob.model, registry.TURN_TRIM)
    outputs = {}
    for sign in (1.0, -1.0):
        # on this process alone: under MPI only rank 0 summarizes, and a Problem on the world
        # communicator would wait in its setup for the other ranks
        sub = om.Problem(reports=False, comm=MPI.COMM_SELF if MPI else None)
        sub.model.add_subsystem(
            'g',
            TrimGroup(
                load_factor=n * (1.0 + sign * step),
                environment=case.environment,
                model_options=group.options['model_options'],
            ),
            promotes=['*'],
        )
        sub.setup()
        sub.final_setup()
        # the group's inputs (the design and the couplings) as the study's turn trim sees them
        for abs_name, meta in sub.model.list_inputs(prom_name=True, out_stream=None):
            here = registry.TURN_TRIM + abs_name[len('g') :]
            sub.set_val(meta['prom_name'], prob.get_val(here))
        for q in registry.TRIM_UNKNOWNS:
            sub.set_val(q.name, prob.get_val(f'{registry.TURN_TRIM}.{q.name}'))
        sub.run_model()
        outputs[sign] = sub
    total = 0.0
    prefix = f'{registry.TURN_TRIM}.'
    for name, mu in mult['constraints'].items():
        if not name.startswith(prefix) or not np.any(mu):
            continue
        local = name[len(prefix) :]
        meta = dict(prob.model.get_constraints()[name], source=local)
        hi = _constraint_value(outputs[1.0], meta)
        lo = _constraint_value(outputs[-1.0], meta)
        total -= float(np.dot(mu, (hi - lo) / (2.0 * step * n)))
    return total


def study_sensitivities(prob, case):
    """
    The sensitivities a study reports: dD*/dT_max, dD*/dn, dD*/dm_max and dD*/dm_min.

    Parameters
    ----------
    prob : om.Problem
        The problem at its optimum.
    case : Case
        Its case.

    Returns
    -------
    dict
        ``dD_dTmax_m_per_s``, ``dD_dn_m``, ``dD_dmass_upper_m_per_kg``,
        ``dD_dmass_lower_m_per_kg`` (None where the study has no such limit), the relative
        ``kkt_residual`` and the ``active`` constraints.
    """
    mult = multipliers(prob)
    c = mult['constraints']
    out = {
        'dD_dTmax_m_per_s': None,
        'dD_dn_m': None,
        'dD_dmass_upper_m_per_kg': None,
        'dD_dmass_lower_m_per_kg': None,
        'kkt_residual': mult['kkt_residual'],
        'active': mult['active'],
    }
    name = registry.MANEUVER_TIME.name
    if case.maneuver is not None and name in c:
        out['dD_dTmax_m_per_s'] = float(np.sum(c[name]))
    if case.mass_bounds is not None and 'mass' in c:
        mu = float(np.sum(c['mass']))
        value = float(prob.get_val('mass')[0])
        lo, hi = case.mass_bounds
        # the multiplier belongs to the bound the mass sits at
        upper = abs(value - hi) <= abs(value - lo)
        out['dD_dmass_upper_m_per_kg'] = mu if upper else 0.0
        out['dD_dmass_lower_m_per_kg'] = 0.0 if upper else mu
    if case.turn_load_factor is not None:
        out['dD_dn_m'] = load_factor_sensitivity(prob, case, mult)
    return out
