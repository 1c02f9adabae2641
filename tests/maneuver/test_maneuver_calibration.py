"""
The maneuver model's one calibrated scalar and its predictions (SPEC sections 10-12;
docs/model.md 5, docs/identification.md 13.5).

The memory-rotation limit is calibrated on the nominal turn alone; the cavitator limit is the
reference's 4.5 deg. The other four published turn times are predictions: the integration tier
checks them against the table of docs/identification.md 13.5 and the two changes' signs.
The slow checks show that the calibrated value brackets its target (a 3 % step either side puts
the target between the two times) and re-run the calibration.
"""

from dataclasses import replace

import numpy as np
import pytest

from scmdao.maneuver import calibration as cal
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS as LIM
from scmdao.maneuver.reference_designs import REFERENCE_DESIGNS, reference_design
from scmdao.maneuver.solve import maneuver

#: scmdao's error against the reference at each design (docs/identification.md 13.5), in percent.
PREDICTED_ERROR = {'A1': +5.8, 'B_active': -7.5, 'A2': -7.2, 'C_active': -18.0}


def _rotation(k):
    return replace(LIM, max_memory_rotation=k)


def test_nominal_time_at_the_calibrated_rotation_limit():
    # SPEC sections 10 and 12: 4.9927 s; the calibration leaves it within 0.2 %
    assert maneuver().time == pytest.approx(cal.NOMINAL_MANEUVER_TIME, rel=2e-3)
    assert REFERENCE_DESIGNS['nominal'][1] == cal.NOMINAL_MANEUVER_TIME


def test_cavitator_limit_is_the_reference_trim_angle():
    # not fitted: the reference's A2 level trim holds the cavitator at -4.5000 deg (SPEC 12)
    assert LIM.controls.cavitator_angle_max == pytest.approx(np.deg2rad(4.5), rel=1e-15)


@pytest.fixture(scope='module')
def predicted():
    return {name: maneuver(reference_design(name)).time for name in PREDICTED_ERROR}


@pytest.mark.integration
@pytest.mark.parametrize('name', list(PREDICTED_ERROR))
def test_prediction_at_a_reference_design(predicted, name):
    # the documented error, to 0.5 percentage point: a model change that moves it shows here
    error = 100.0 * (predicted[name] / REFERENCE_DESIGNS[name][1] - 1.0)
    assert error == pytest.approx(PREDICTED_ERROR[name], abs=0.5)


@pytest.mark.integration
def test_design_changes_have_the_reference_sign(predicted):
    # A1 -> B-active: the reference turns 1.3 % faster; A2 -> C-active: 14.6 % slower
    assert predicted['B_active'] < predicted['A1']
    assert predicted['C_active'] > predicted['A2']


@pytest.mark.slow
def test_rotation_limit_brackets_the_nominal_time():
    k = LIM.max_memory_rotation
    slow, fast = maneuver(limits=_rotation(0.97 * k)).time, maneuver(limits=_rotation(1.03 * k))
    assert slow > cal.NOMINAL_MANEUVER_TIME > fast.time


@pytest.mark.slow
def test_calibration_re_derives_the_value():
    k = cal.calibrate_memory_rotation(xtol=1e-9)
    assert k == pytest.approx(LIM.max_memory_rotation, rel=1e-4)
