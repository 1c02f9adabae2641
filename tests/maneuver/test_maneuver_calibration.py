"""
The two calibrated maneuver scalars re-derived (SPEC sections 10-11; docs/model.md, section 5).

The default suite checks the two maneuver facts at the calibrated values (the nominal time and
the A1 ratio, each to 0.2 %). The slow checks show that each calibrated value brackets its
target (a 3 % step either side puts the target between the two times, so the calibration's root
lies within that step; each step is a new NLP structure to build) and re-run the calibrations.
"""

import json
from dataclasses import replace
from pathlib import Path

import pytest

from scmdao.geometry.design import nominal_design
from scmdao.maneuver import calibration as cal
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS as LIM
from scmdao.maneuver.solve import maneuver

#: The A1 optimum (cases/a1_reduced.toml), as recorded in docs/model.md;
#: tests/problem/test_problem.py re-finds it with the study.
A1 = json.loads((Path(__file__).parents[1] / 'data' / 'a1_optimum.json').read_text())
A1_DESIGN = {**nominal_design(), **A1['design']}


def _rotation(k):
    return replace(LIM, max_memory_rotation=k)


def _cavitator(c):
    return replace(LIM, controls=replace(LIM.controls, cavitator_angle_max=c))


def test_nominal_time_at_the_calibrated_rotation_limit():
    # SPEC section 10: 4.99 s; the calibration leaves it within 0.2 %
    assert maneuver().time == pytest.approx(cal.NOMINAL_MANEUVER_TIME, rel=2e-3)


def test_a1_ratio_at_the_calibrated_cavitator_limit():
    # SPEC section 11: T(A1) / T(nominal) = 5.55 / 4.99
    assert maneuver(A1_DESIGN).time / maneuver().time == pytest.approx(cal.A1_TIME_RATIO, rel=2e-3)


@pytest.mark.slow
def test_rotation_limit_brackets_the_nominal_time():
    k = LIM.max_memory_rotation
    slow, fast = maneuver(limits=_rotation(0.97 * k)).time, maneuver(limits=_rotation(1.03 * k))
    assert slow > cal.NOMINAL_MANEUVER_TIME > fast.time


@pytest.mark.slow
def test_cavitator_limit_brackets_the_a1_ratio():
    c = LIM.controls.cavitator_angle_max
    ratios = []
    for f in (0.97, 1.03):
        lim = _cavitator(f * c)
        ratios.append(maneuver(A1_DESIGN, limits=lim).time / maneuver(limits=lim).time)
    assert ratios[0] > cal.A1_TIME_RATIO > ratios[1]


@pytest.mark.slow
def test_calibrations_re_derive_the_values():
    k = cal.calibrate_memory_rotation(xtol=1e-6)
    assert k == pytest.approx(LIM.max_memory_rotation, rel=1e-3)
    c = cal.calibrate_cavitator_limit(A1_DESIGN, xtol=1e-6)
    assert c == pytest.approx(LIM.controls.cavitator_angle_max, rel=1e-3)
