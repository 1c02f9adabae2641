"""The lowest-thrust trim from several deterministic starts: it depends on the design alone."""

import pytest

from scmdao.cavity.environment import Environment
from scmdao.trim.solve import TRIM_STARTS, start_guess, trim

#: The nominal vehicle at 1 m depth has two level-trim branches (docs/model.md, "Trim"): a
#: fin-supported trim near the wall and a planing trim at the S25 depth limit.
DEEP = Environment(depth=1.0)


def _start(k):
    return start_guess(78.0, 0.0, TRIM_STARTS[k])


@pytest.fixture(scope='module')
def branches():
    single = [
        trim(env=DEEP, guess=_start(k), multistart=False, fallback=False)
        for k in range(len(TRIM_STARTS))
    ]
    # some start reaches the planing branch (at its S25 limit)
    planing = max(single, key=lambda r: r.constraints['planing_depth'])
    multi = trim(env=DEEP)
    return planing, multi


def test_two_branches_are_both_trims(branches):
    planing, multi = branches
    for r in branches:
        assert r.success and r.feasible
        assert r.residual_norm < 1e-6
    # the planing branch sits at the S25 limit 0.3 R_veh; the other does not touch the wall
    assert planing.constraints['planing_depth'] == pytest.approx(0.03, abs=1e-8)
    assert multi.constraints['planing_depth'] < 0.0
    # two distinct trims of the same design; the multi-start keeps the lower thrust
    assert planing.thrust - multi.thrust > 5000.0


def test_multistart_keeps_the_lowest_of_every_start(branches):
    _, multi = branches
    thrusts = []
    for k in range(len(TRIM_STARTS)):
        r = trim(env=DEEP, guess=_start(k), multistart=False, fallback=False)
        thrusts.append(r.thrust)
    assert multi.thrust == pytest.approx(min(thrusts), rel=1e-9)


def test_result_does_not_depend_on_the_guess(branches):
    planing, multi = branches
    # started from the planing branch, the multi-start still returns the lower one
    again = trim(env=DEEP, guess=planing.vector)
    assert again.thrust == pytest.approx(multi.thrust, rel=1e-9)


def test_nominal_trim_unchanged_by_the_starts():
    # SPEC section 10: the calibrated nominal thrust, whatever start finds it
    assert trim().thrust == pytest.approx(18317.6, rel=1e-6)
    assert trim(multistart=False).thrust == pytest.approx(18317.6, rel=1e-6)
