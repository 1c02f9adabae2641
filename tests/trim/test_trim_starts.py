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


#: C-active's best design known (docs/studies.md) as the driver hands it over, a few ulps from
#: the bounds it sits on: its n = 2 turn trim holds the cavitator at its 4.5 deg limit.
AT_CAVITATOR_LIMIT = {
    'cavitator_diameter': 0.040000000000000015,
    'fin_span': 0.15,
    'fin_root_x': 2.4411543410709178,
    'radius': 0.09055672595140073,
    'length': 4.499999999999999,
    'cone_length': 0.4499999999999993,
    'aft_length': 0.044999999999999984,
    'speed': 116.45371458862883,
}


def test_a_turn_trim_at_a_control_limit_is_found_from_the_level_trim():
    # every deterministic start ends on the high-thrust branch, infeasible (a fin out of the
    # cavity); the start from the design's own level trim finds the feasible one
    alone = trim(AT_CAVITATOR_LIMIT, load_factor=2.0, fallback=False, raise_on_failure=False)
    assert not alone.success and alone.thrust > 2.0e4
    level = trim(AT_CAVITATOR_LIMIT)
    turn = trim(AT_CAVITATOR_LIMIT, load_factor=2.0)
    assert turn.success and turn.feasible and turn.residual_norm < 1e-8
    assert min(v for k, v in turn.constraints.items() if k.startswith('fin_immersion')) > 0.09
    # a 60 deg bank at n = 2, the cavitator at its limit, about the level trim's thrust
    assert turn.unknowns['roll'] == pytest.approx(-1.0472, abs=1e-3)
    assert abs(turn.cavitator_angle) == pytest.approx(0.0785398, rel=1e-6)
    assert turn.thrust == pytest.approx(level.thrust, rel=0.01)
    # the same trim as the unperturbed design's, whose starts do find it
    exact = dict(
        AT_CAVITATOR_LIMIT, cavitator_diameter=0.04, length=4.5, cone_length=0.45, aft_length=0.045
    )
    assert turn.thrust == pytest.approx(trim(exact, load_factor=2.0).thrust, rel=1e-6)
