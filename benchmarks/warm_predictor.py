"""
Experiment: a first-order predictor of the maneuver's primal-dual solution for warm starts.

At a solution (x*, lam*) for parameters p, with the strictly active constraints A (the equality
rows and the inequality rows and bounds with nonzero multipliers) held active, the solution moves
with p as the linearized KKT conditions say (Fiacco 1976; Pirnay, Lopez-Negrete and Biegler 2012,
sIPOPT):

    [ W_FF   J_AF^T ] [ dx_F  ]     [ (d grad_x L / dp) dp ]
    [ J_AF   0      ] [ dlam_A ] = - [ (d g_A / dp) dp      ]

with W the Hessian of the Lagrangian, J the constraint Jacobian and F the variables not held at a
bound; the right-hand side is a central difference of g and J^T lam along dp. The script compares
IPOPT's primal-dual warm start from this prediction with the warm start the package uses
(`ManeuverNLP.predict`: the previous solution, speeds and positions scaled with the design
speed), for a few design steps of the nominal, under several warm-start option sets.

Result on this machine (docs/model.md 12.7): the prediction of T is good (1e-4 relative for a
1 % speed step), but IPOPT needs more iterations from it (80 against 34 for V +1 %), under every
option set tried, so the package does not use it.

Run:  .venv/bin/python benchmarks/warm_predictor.py
"""

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Multipliers below this magnitude mark an inequality row or a bound as inactive.
ACTIVE_MULTIPLIER = 1e-8
#: Regularization of the linearized KKT matrix (both blocks), as IPOPT's delta_w and delta_c.
REGULARIZATION = 1e-9


def as_sparse(m):
    """A CasADi matrix as a scipy CSC matrix."""
    return sp.csc_matrix(ca.DM(m).sparse())


def held_active_set(lam_x, lam_g, lbg, ubg, lbx, ubx):
    """
    The rows and the variables of the linearized KKT system, with the active set held.

    Returns
    -------
    tuple of ndarray
        ``(rows, free)``: the equality rows and the inequality rows with a multiplier above
        `ACTIVE_MULTIPLIER`; the variables neither fixed nor held at a bound.
    """
    rows = np.flatnonzero((lbg == ubg) | (np.abs(lam_g) > ACTIVE_MULTIPLIER))
    free = np.flatnonzero((lbx < ubx) & (np.abs(lam_x) <= ACTIVE_MULTIPLIER))
    return rows, free


def full_hessian(upper):
    """The symmetric Hessian from its upper triangle (nlpsol's ``nlp_hess_l``)."""
    return upper + upper.T - sp.diags(upper.diagonal())


def kkt_matrix(jac, upper, rows, free):
    """
    The regularized KKT matrix of the held active set.

    Parameters
    ----------
    jac : scipy.sparse matrix
        The constraint Jacobian.
    upper : scipy.sparse matrix
        The upper triangle of the Hessian of the Lagrangian (nlpsol's ``nlp_hess_l``).
    rows, free : ndarray
        From `held_active_set`.

    Returns
    -------
    scipy.sparse.csc_matrix
        ``[[W_FF + r I, J_AF^T], [J_AF, -r I]]`` with r = `REGULARIZATION`.
    """
    w = full_hessian(upper)
    ja = jac[rows][:, free]
    # IPOPT's own regularization of the KKT matrix, small: a degenerate active set (a
    # multiplier just above the threshold on a dependent row) must not make it singular
    return sp.bmat(
        [
            [w[free][:, free] + REGULARIZATION * sp.identity(free.size), ja.T],
            [ja, -REGULARIZATION * sp.identity(rows.size)],
        ],
        format='csc',
    )


def first_order_step(jac_g, hess_lag, x, lam_x, lam_g, p, p_new, lbg, ubg, lbx, ubx):
    """
    The predicted change (dx, dlam_g) of the primal-dual solution for parameters p -> p_new.

    Parameters
    ----------
    jac_g, hess_lag : casadi.Function
        nlpsol's ``nlp_jac_g`` ``(x, p) -> (g, J)`` and ``nlp_hess_l``
        ``(x, p, lam_f, lam_g) -> triu(W)``.
    x, lam_x, lam_g : ndarray
        The solution and its multipliers.
    p, p_new : ndarray
        Old and new parameters.
    lbg, ubg, lbx, ubx : ndarray
        Bounds of g and x.

    Returns
    -------
    tuple of ndarray or None
        ``(dx, dlam_g)``, or None if the linearized KKT system is singular.
    """
    dp = np.asarray(p_new, dtype=float) - np.asarray(p, dtype=float)
    if not np.any(dp):
        return np.zeros_like(x), np.zeros_like(lam_g)
    t = 1e-6 / max(np.max(np.abs(dp) / np.maximum(np.abs(p), 1e-12)), 1e-300)
    g_hi, j_hi = jac_g(x, p + t * dp)
    g_lo, j_lo = jac_g(x, p - t * dp)
    g_dp = (np.asarray(g_hi) - np.asarray(g_lo)).ravel() / (2 * t)
    lxp_dp = (as_sparse(j_hi) - as_sparse(j_lo)).T @ lam_g / (2 * t)
    rows, free = held_active_set(lam_x, lam_g, lbg, ubg, lbx, ubx)
    kkt = kkt_matrix(as_sparse(jac_g(x, p)[1]), as_sparse(hess_lag(x, p, 1.0, lam_g)), rows, free)
    rhs = -np.concatenate([lxp_dp[free], g_dp[rows]])
    with np.errstate(all='ignore'):
        try:
            sol = spla.spsolve(kkt, rhs)
        except RuntimeError:
            return None
    if not np.all(np.isfinite(sol)):
        return None
    dx, dlam = np.zeros_like(x), np.zeros_like(lam_g)
    dx[free] = sol[: free.size]
    dlam[rows] = sol[free.size :]
    return dx, dlam


def main():
    """Warm-start iterations from both predictions, for three design steps and four option sets."""
    from scmdao.geometry.design import make_design
    from scmdao.maneuver.transcription import ManeuverNLP
    from scmdao.trim.solve import trim

    nlp = ManeuverNLP(40)
    chi = np.deg2rad(40.0)
    d = make_design({})
    p = nlp.parameters(d.as_dict(), chi)
    level = trim(d, limits=nlp.limits.controls).vector
    turn = trim(d, load_factor=1.5, limits=nlp.limits.controls).vector
    r = nlp.solve(p, nlp.initial_guess(level, turn, d.speed, chi))
    jac_g, hess_lag = nlp._cold.get_function('nlp_jac_g'), nlp._cold.get_function('nlp_hess_l')
    base = dict(nlp._warm_options)
    push = {
        f'ipopt.warm_start_{k}': 1e-12
        for k in ('bound_push', 'slack_bound_push', 'mult_bound_push', 'bound_frac')
    }
    variants = {
        'package (adaptive mu, mu_init 1e-6)': {},
        'monotone mu': {'ipopt.mu_strategy': 'monotone'},
        'monotone, mu_init 1e-8': {'ipopt.mu_strategy': 'monotone', 'ipopt.mu_init': 1e-8},
        'monotone, mu_init 1e-9, pushes 1e-12': {
            'ipopt.mu_strategy': 'monotone',
            'ipopt.mu_init': 1e-9,
            **push,
        },
    }
    steps = {
        'V +1 %': {'speed': d.speed * 1.01},
        'd_c +2 %': {'cavitator_diameter': d.cavitator_diameter * 1.02},
        'fin span +3 %': {'fin_span': d.fin_span * 1.03},
    }
    print('IPOPT iterations of the warm start: package prediction / first-order prediction')
    print(f'{"options":40s}' + ''.join(f'{k:>18s}' for k in steps))
    ineq = nlp._lbg < nlp._ubg
    for name, extra in variants.items():
        nlp._warm_options, nlp._warm_solver = dict(base, **extra), None
        cells = []
        for change in steps.values():
            p2 = nlp.parameters(make_design(d.as_dict(), **change).as_dict(), chi)
            a = nlp.solve(p2, nlp.predict(r, p2), warm=r.multipliers)
            dx, dlam = first_order_step(
                jac_g,
                hess_lag,
                r.vector,
                *r.multipliers,
                p,
                p2,
                nlp._lbg,
                nlp._ubg,
                nlp._lbx,
                nlp._ubx,
            )
            lam_g = r.multipliers[1] + dlam
            lam_g[ineq & (np.sign(lam_g) != np.sign(r.multipliers[1]))] = 0.0
            b = nlp.solve(p2, r.vector + dx, warm=(r.multipliers[0], lam_g))
            cells.append(f'{a.iterations:>8d} / {b.iterations:<7d}')
        print(f'{name:40s}' + ''.join(f'{c:>18s}' for c in cells))


if __name__ == '__main__':
    main()
