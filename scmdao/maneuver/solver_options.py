"""IPOPT options of the maneuver NLP: one set for cold starts, one for primal-dual warm starts."""

from scmdao.core.solver_stop import stop_option

#: IPOPT iteration limit of a cold start: on the 40 seeded designs of
#: benchmarks/bench_cold_solves.py every converged start needed fewer, except one start of one
#: design (389) whose answer another start matched to 1 %; a start that wanders longer is
#: abandoned for the next one (docs/model.md 12.4).
COLD_START_MAX_ITER = 300

#: Options of a warm start from a previous primal-dual point: keep it, push nothing off bounds.
WARM_START_OPTIONS = {
    'ipopt.warm_start_init_point': 'yes',
    'ipopt.warm_start_bound_push': 1e-9,
    'ipopt.warm_start_bound_frac': 1e-9,
    'ipopt.warm_start_slack_bound_push': 1e-9,
    'ipopt.warm_start_slack_bound_frac': 1e-9,
    'ipopt.warm_start_mult_bound_push': 1e-9,
    'ipopt.mu_init': 1e-6,
}


def solver_options(max_iter, max_wall_time, ipopt_options=None):
    """
    The ``nlpsol`` options of the cold and the warm solver.

    Parameters
    ----------
    max_iter : int
        IPOPT iteration limit (a cold start stops at `COLD_START_MAX_ITER` if lower).
    max_wall_time : float or None
        IPOPT wall-time limit (s); None: none (IPOPT's default).
    ipopt_options : dict or None
        Further IPOPT options, by IPOPT's names (without the ``ipopt.`` prefix).

    Returns
    -------
    tuple of dict
        ``(cold, warm)``.
    """
    base = {
        'ipopt.print_level': 0,
        'ipopt.sb': 'yes',
        'print_time': False,
        # the envelope derivatives -lam_p are only as accurate as the multipliers: at tol = 1e-9
        # they were 3.4e-4 relative off the central differences of T* on the nominal, at 1e-12
        # 5e-5, for about as many iterations (docs/model.md 12.1)
        'ipopt.tol': 1e-12,
        'ipopt.constr_viol_tol': 1e-9,
        'ipopt.acceptable_tol': 1e-6,
        'ipopt.max_iter': max_iter,
        'ipopt.mu_strategy': 'adaptive',
        'ipopt.linear_solver': 'mumps',
        'calc_lam_p': True,
        # a signal, or the wall-time budget of a `maneuver` call, stops IPOPT at an iteration's end
        **stop_option(),
    }
    if max_wall_time is not None:
        base['ipopt.max_wall_time'] = float(max_wall_time)
    base.update({f'ipopt.{k}': v for k, v in (ipopt_options or {}).items()})
    cold = dict(base, **{'ipopt.max_iter': min(max_iter, COLD_START_MAX_ITER)})
    warm = dict(base, **WARM_START_OPTIONS)
    return cold, warm
