"""
The minimum-time maneuver of a design: ``scmdao.api.maneuver``.

The NLP is built once per (intervals, environment, options, limits) and cached; each call sets
the design as NLP parameters. A cold solve tries starting guesses (a steady turn trim at
several load factors between level-trim ends) in turn until ``starts`` of them (default one)
have converged, and keeps the fastest; a warm solve starts from a previous result's primal-dual
point.

What decides a result is bounded by counts, never by time: IPOPT's iteration limit per solve
(`maneuver_nlp`'s ``max_iter``) and the number of starts. A wall-time bound is there only on
request, as a guard against a hang (``max_wall_time``: default None, none), across the call's
warm solve and cold starts. IPOPT's options are fixed when its NLP is built, so the remaining
time cannot be handed to a solve as an option: the solve's iteration callback
(`scmdao.core.solver_stop.deadline`, in any thread) stops it at the first IPOPT iteration that
ends past the budget, and no further start is tried. A call that runs out of time raises
`ManeuverError` saying so, even if a start had converged before: which starts finish in time
depends on the machine, and the answer must not.
"""

import time
from functools import lru_cache

import numpy as np

from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
from scmdao.core.errors import integer, number
from scmdao.core.solver_stop import deadline
from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
from scmdao.geometry.design import Design, make_design
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.maneuver.arguments import maneuver_arguments, nlp_arguments
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.result import ManeuverError
from scmdao.maneuver.transcription import ManeuverNLP
from scmdao.trim.solve import TrimError, trim

#: Load factors of the steady-turn trims used as cold-start guesses, in the order tried. On 60
#: intervals, on the nominal, the A1 optimum and the 28 designs of
#: benchmarks/data/a2_random_designs.json that trim, n = 1.5 first finds the fastest of the three
#: in 24 of the 29 solved and is within 0.08 % in the other 5; with n = 2 second, the worst
#: design costs 446 iterations, not 746 (docs/solver_notes.md 12.4).
START_LOAD_FACTORS = (1.5, 2.0, 1.2)
#: Load factors of the further cold starts tried only when the starts above did not give
#: `DEFAULT_STARTS` converged ones (faster turns than the default guesses; docs/model.md 12.4).
FALLBACK_LOAD_FACTORS = (2.5, 3.0)
#: Converged cold starts whose fastest is the answer: the first alone was more than 0.2 % slower
#: than the fastest of all five guesses at 2 of 33 designs (0.61 % and 0.29 %), the faster of two
#: at none (docs/solver_notes.md 12.4).
DEFAULT_STARTS = 2
#: Default bound on the wall time of one `maneuver` call (s): None, no bound (counts bound the
#: work; a time bound would let the machine's speed decide which starts are tried).
MAX_WALL_TIME = None


def maneuver_nlp(
    intervals=DEFAULT_INTERVALS,
    env=DEFAULT_ENVIRONMENT,
    opts=DEFAULT_OPTIONS,
    limits=DEFAULT_MANEUVER_LIMITS,
    max_iter=500,
    max_wall_time=None,
):
    """
    The cached `ManeuverNLP` for a problem structure.

    Parameters
    ----------
    intervals : int
        Number of grid intervals.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ManeuverLimits
        Control and path limits.
    max_iter : int
        IPOPT iteration limit.
    max_wall_time : float or None
        IPOPT's wall-time limit per solve (s); None (default): none, a hang guard only on request.

    Returns
    -------
    ManeuverNLP
        The NLP.
    """
    intervals, env, opts, limits, max_iter, max_wall_time = nlp_arguments(
        intervals, env, opts, limits, max_iter, max_wall_time
    )
    # one cache key per structure, however the arguments were passed
    return _cached_nlp(intervals, env, opts, limits, max_iter, max_wall_time)


@lru_cache(maxsize=8)
def _cached_nlp(intervals, env, opts, limits, max_iter, max_wall_time):
    return ManeuverNLP(
        intervals, env=env, opts=opts, limits=limits, max_iter=max_iter, max_wall_time=max_wall_time
    )


def _design(design, speed):
    d = design if isinstance(design, Design) else make_design(design)
    if speed is not None:
        d = make_design(d.as_dict(), speed=float(speed))
    return d


def _level_trim(d, env, opts, limits, warm_start, level_guess=None):
    """
    The level trim that starts the maneuver.

    From the default starts, else from the given guess (a study's own level trim), else from a
    warm start's first node.
    """
    guesses = [None]
    if level_guess is not None:
        guesses.append(np.asarray(level_guess, dtype=float))
    if warm_start is not None:
        y0 = [
            warm_start.states[k][0] for k in ('roll', 'pitch', 'yaw', 'u', 'v', 'w', 'p', 'q', 'r')
        ]
        guesses.append(np.array(y0 + list(warm_start.start_controls.values())))
    err = None
    for guess in guesses:
        try:
            return trim(d, env=env, opts=opts, limits=limits.controls, guess=guess).vector
        except TrimError as e:
            err = e
    raise ManeuverError(
        f'the design cannot trim in level flight, so it cannot start the maneuver: {err}'
    )


class _Budget:
    """The wall time left to one `maneuver` call."""

    def __init__(self, seconds):
        self.seconds = np.inf if seconds is None else seconds
        self.t0 = time.perf_counter()
        self.hit = False  # the budget is spent

    def left(self):
        return self.seconds - (time.perf_counter() - self.t0)

    def elapsed(self):
        return time.perf_counter() - self.t0


def _solve_within(budget, nlp, *args, **kwargs):
    """
    ``nlp.solve(*args, **kwargs)`` stopped when the budget is spent; None if none was left.

    The solve's iteration callback stops IPOPT at the end of the first iteration past the budget
    (status ``User_Requested_Stop``: a failed result).
    """
    left = budget.left()
    if left <= 0.0:
        budget.hit = True
        return None
    if not np.isfinite(left):  # no bound
        return nlp.solve(*args, **kwargs)
    with deadline(budget.t0 + budget.seconds) as end:
        result = nlp.solve(*args, **kwargs)
    # a solve stopped by the budget (status User_Requested_Stop), or one that ended past it: the
    # call stops (no result is an answer once the budget is spent)
    budget.hit = end.reached or budget.left() <= 0.0
    return result


def _bound_hit(result):
    """Which bound of IPOPT a failed result hit, for its message ('' if none)."""
    if result.status == 'Maximum_Iterations_Exceeded':
        return " (IPOPT's iteration limit, maneuver_nlp(max_iter=...), was hit)"
    if result.status == 'Maximum_WallTime_Exceeded':
        return " (IPOPT's wall-time limit, maneuver_nlp(max_wall_time=...), was hit)"
    return ''


def maneuver(
    design=None,
    speed=None,
    heading_change_deg=40.0,
    intervals=DEFAULT_INTERVALS,
    env=DEFAULT_ENVIRONMENT,
    opts=DEFAULT_OPTIONS,
    limits=DEFAULT_MANEUVER_LIMITS,
    fixed_time=None,
    warm_start=None,
    start_load_factors=START_LOAD_FACTORS,
    starts=DEFAULT_STARTS,
    raise_on_failure=True,
    max_wall_time=MAX_WALL_TIME,
    level_guess=None,
):
    """
    Solve the minimum-time heading change of a design (SPEC section 7).

    Parameters
    ----------
    design : Design, Mapping or None
        The vehicle (nominal if None).
    speed : float or None
        Design speed V (m/s) at start and end; default the design's.
    heading_change_deg : float
        Heading change (deg), positive to port.
    intervals : int
        Grid intervals N.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.
    limits : ManeuverLimits
        Control and path limits.
    fixed_time : float or None
        Solve for this final time instead of minimizing it (a feasibility problem).
    warm_start : ManeuverResult or None
        A previous solution (of the same intervals and limits) to start from.
    start_load_factors : sequence of float
        Load factors of the cold-start guesses, in the order they are tried; after them, the
        further guesses of `FALLBACK_LOAD_FACTORS`.
    starts : int
        Number of converged cold starts to collect before keeping the fastest (default
        `DEFAULT_STARTS`, 2: the faster of the first two that converge, within 0.2 % of the
        fastest of all five guesses at each of 33 designs, where the first alone missed it by up
        to 0.61 %; docs/solver_notes.md 12.4). 1 is the first converged start, at half the cost.
    raise_on_failure : bool
        Raise `ManeuverError` if no solve converges (default); else return the last result.
    max_wall_time : float or None
        A guard against a hang (s), None (default) for none: the warm solve, the trims and
        every cold start together; the first call for a problem structure also builds its NLP
        (cached), which the bound does not count. When it is spent the running solve is
        stopped at the end of its IPOPT iteration, no further start is tried, and the call
        raises (a start that converged before is not returned: the answer must not depend on
        the machine's speed).
    level_guess : array_like or None
        The 15 unknowns of a level trim of this design (in ``TRIM_UNKNOWNS`` order), for
        instance the study's own: tried as a start of the maneuver's level trim when the default
        starts fail (a trim that the standalone starts miss, on another branch).

    Returns
    -------
    ManeuverResult
        Time, histories, margins and the sensitivities dT*/dp.

    Raises
    ------
    ManeuverError
        If no solve converged (with ``raise_on_failure``), naming the bound that was hit.
    InputError
        On an argument of the wrong type or value (`scmdao.maneuver.arguments`), checked
        before any work: a number of intervals or starts above its hard limit included.
    """
    # every argument checked at the door, before any work (its types, values and limits)
    maneuver_arguments(**locals())
    d = _design(design, speed)
    heading_change_deg = number('heading_change_deg', heading_change_deg, positive=True)
    intervals = integer('intervals', intervals, minimum=4)
    starts = integer('starts', starts, minimum=1)
    if fixed_time is not None:
        fixed_time = number('fixed_time', fixed_time, positive=True)
    if max_wall_time is not None:
        max_wall_time = number('max_wall_time', max_wall_time, positive=True)
    chi = np.deg2rad(heading_change_deg)
    nlp = maneuver_nlp(intervals, env, opts, limits)
    # the budget covers the solves and trims, not the one-off build of a new problem structure
    budget = _Budget(max_wall_time)
    p = nlp.parameters(d.as_dict(), chi)
    results = []

    def attempt(x0, **kw):
        r = _solve_within(budget, nlp, p, x0, fixed_time=fixed_time, **kw)
        if r is not None:
            results.append(r)

    if warm_start is not None:
        attempt(nlp.predict(warm_start, p), warm=warm_start.multipliers)
    if not (results and results[-1].success) and not budget.hit:
        level = _level_trim(d, env, opts, limits, warm_start, level_guess)
        tried = 0
        for n in (*start_load_factors, *FALLBACK_LOAD_FACTORS):
            if sum(r.success for r in results) >= starts:
                break
            if budget.hit or budget.left() <= 0.0:
                budget.hit = True
                break
            try:
                turn = trim(d, load_factor=n, env=env, opts=opts, limits=limits.controls)
            except TrimError:
                continue
            tried += 1
            attempt(nlp.initial_guess(level, turn.vector, d.speed, chi, time_guess=fixed_time))
        if not tried and not budget.hit:
            attempt(nlp.initial_guess(level, level, d.speed, chi, time_guess=fixed_time or 5.0))
    good = [r for r in results if r.success and not budget.hit]
    if good:
        best = min(good, key=lambda r: r.time)
        best.solve_time = sum(r.solve_time for r in results)
        best.iterations_total = sum(r.iterations for r in results)
        return best
    spent = (
        f' (the wall-time bound of the whole call, maneuver(max_wall_time={max_wall_time:g}), '
        f'was hit after {budget.elapsed():.1f} s; no further start was tried)'
        if budget.hit
        else ''
    )
    if not results:
        # the budget was spent before any solve could start
        raise ManeuverError(
            f'maneuver NLP not solved: no start was tried{spent}; heading change '
            f'{heading_change_deg} deg; design {dict(d.as_dict())}'
        )
    last = results[-1]
    if raise_on_failure:
        raise ManeuverError(
            f'maneuver NLP failed: IPOPT status {last.status!r} after {last.iterations} '
            f'iterations ({len(results)} start(s))'
            + (spent or _bound_hit(last))
            + f'; heading change {heading_change_deg} deg'
            + (f', fixed time {fixed_time} s' if fixed_time is not None else '')
            + f'; design {dict(d.as_dict())}'
        )
    return last
