"""Refusal of malformed designs with messages that say what is wrong (make_design)."""

import math

import pytest

from scmdao.geometry.design import (
    DESIGN_VARIABLES,
    FIXED_PARAMETERS,
    design_vector,
    make_design,
    nominal_design,
)


def _error(**kw):
    with pytest.raises(ValueError) as exc:
        make_design(**kw)
    return str(exc.value)


def test_nominal_is_valid():
    d = make_design()
    assert d.as_dict() == nominal_design()
    assert d.fuselage_length == pytest.approx(2.72, rel=1e-14)
    assert list(design_vector(d)) == [nominal_design()[k] for k in DESIGN_VARIABLES]


@pytest.mark.parametrize('name', [*DESIGN_VARIABLES, *FIXED_PARAMETERS])
@pytest.mark.parametrize('value', [-0.1, 0.0])
def test_non_positive_value(name, value):
    msg = _error(**{name: value})
    assert repr(name) in msg
    assert str(float(value)) in msg
    assert '(0, inf)' in msg


@pytest.mark.parametrize('name', ['radius', 'speed', 'fin_chord'])
@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_not_finite(name, value):
    msg = _error(**{name: value})
    assert repr(name) in msg
    assert str(value) in msg
    assert '> 0' in msg


@pytest.mark.parametrize('value', ['abc', None, [0.1, 0.2], object()])
def test_not_a_number_names_variable_and_value(value):
    msg = _error(fin_span=value)
    assert "'fin_span'" in msg
    assert repr(value) in msg
    assert 'not a number' in msg


@pytest.mark.parametrize('value', ['abc', None])
def test_not_a_number_states_allowed_range(value):
    msg = _error(fin_span=value)
    assert '(0, inf)' in msg


def test_unknown_name():
    msg = _error(wingspan=1.0)
    assert 'wingspan' in msg
    # the allowed names are listed
    for name in (*DESIGN_VARIABLES, *FIXED_PARAMETERS):
        assert name in msg


def test_unknown_name_states_value():
    assert '1.2345' in _error(wingspan=1.2345)


@pytest.mark.parametrize('x_fin', [1.0, 1.1999, 3.9201, 4.5])
def test_fin_root_outside_fuselage(x_fin):
    msg = _error(fin_root_x=x_fin)
    assert "'fin_root_x'" in msg
    assert str(x_fin) in msg
    # [L_cone, L_cone + L_fuselage] = [1.2, 1.2 + 2.72]
    assert '[1.2, 3.92]' in msg


@pytest.mark.parametrize('x_fin', [1.2, 2.5, 3.92])
def test_fin_root_on_fuselage_accepted(x_fin):
    assert make_design(fin_root_x=x_fin).fin_root_x == x_fin


def test_fin_root_range_follows_the_other_dimensions():
    # a longer cone moves the lower bound: [2.0, 3.92]
    msg = _error(cone_length=2.0, fin_root_x=1.5)
    assert '[2, 3.92]' in msg
    assert make_design(cone_length=2.0, fin_root_x=2.0).fin_root_x == 2.0


def test_fuselage_length_must_be_positive():
    msg = _error(cone_length=3.0, aft_length=1.0, fin_root_x=3.0)
    assert 'fuselage length' in msg
    assert 'cone_length=3.0' in msg and 'aft_length=1.0' in msg and 'length=4.0' in msg


@pytest.mark.parametrize('name', ['nose_radius', 'aft_radius'])
def test_end_radii_not_larger_than_body(name):
    msg = _error(**{name: 0.11})
    assert repr(name) in msg and '0.11' in msg and '(0, 0.1]' in msg


def test_cavitator_not_wider_than_body():
    msg = _error(cavitator_diameter=0.25)
    assert "'cavitator_diameter'" in msg and '0.25' in msg and '0.2' in msg


def test_mapping_input_and_overrides():
    d = make_design({'radius': 0.12, 'speed': 90.0}, speed=100.0)
    assert d.radius == 0.12 and d.speed == 100.0
    assert d.length == nominal_design()['length']
    with pytest.raises(ValueError, match='radius'):
        make_design({'radius': -1.0})
