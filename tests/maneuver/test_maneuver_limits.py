"""
Every documented maneuver limit is the limit in force.

For each limit of `ManeuverLimits` and `ControlLimits`, and each path constraint, a maneuver in
which it binds shows it active at its documented value (to 1e-6 relative) with a non-zero
multiplier; the margins that `maneuver()` reports are measured against the same values.
"""

from dataclasses import replace

import numpy as np
import pytest

from scmdao.cavity.environment import Environment
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.path import path_constraints
from scmdao.maneuver.solve import maneuver, maneuver_nlp

N = 20  # the limits do not depend on the grid; 20 intervals keep each solve short
LIM = DEFAULT_MANEUVER_LIMITS

#: limit -> (changed limits, design changes, environment) of a maneuver in which it binds; the
#: documented value is the one of the changed limits.
BINDING = {
    'thrust_max': (replace(LIM, controls=replace(LIM.controls, thrust_max=19500.0)), {}, None),
    'cavitator_angle_max': (
        replace(LIM, controls=replace(LIM.controls, cavitator_angle_max=0.055)),
        {},
        None,
    ),
    'fin_angle_max': (
        replace(LIM, controls=replace(LIM.controls, fin_angle_max=0.03)),
        {},
        None,
    ),
    'depth_excursion': (replace(LIM, depth_excursion=0.02), {}, None),
    'max_roll': (replace(LIM, max_roll=0.4), {}, None),
    'max_roll_rate': (replace(LIM, max_roll_rate=0.3), {}, None),
    'max_turn_rate': (replace(LIM, max_turn_rate=0.08), {}, None),
    'max_incidence': (replace(LIM, max_incidence=0.002), {}, None),
    'speed_band': (replace(LIM, speed_band=0.002), {}, None),
    # at 1 m depth the cavity clears the afterbody by 3 mm: the turn planes, here to 0.05 R_veh
    'planing_depth_ratio': (replace(LIM, planing_depth_ratio=0.05), {}, Environment(depth=1.0)),
    # at 1.04 m depth (a higher cavitation number, a narrower cavity) the level trim still
    # exists, but the cavity's offset in the turn closes it on the afterbody
    'cavity_clearance': (LIM, {}, Environment(depth=1.04)),
    'fin_immersion': (LIM, {'fin_span': 0.075}, None),  # short fins: the top one surfaces
    'max_memory_rotation': (LIM, {}, None),  # binds on the nominal turn (calibrated)
}


#: limits shown with the fastest of the three default cold starts (``starts=3``); the others
#: with one (the n = 1.5 turn trim)
ALL_STARTS = {'planing_depth_ratio'}


def _solve(limits, design, env, name=None):
    kw = {} if env is None else {'env': env}
    start = {'starts': 3} if name in ALL_STARTS else {'start_load_factors': (1.5,)}
    r = maneuver(design or None, intervals=N, limits=limits, **kw, **start)
    return r, maneuver_nlp(N, limits=limits, **kw).limit_activity(r)


@pytest.mark.integration
@pytest.mark.parametrize('name', sorted(BINDING))
def test_limit_binds_at_its_documented_value(name):
    limits, design, env = BINDING[name]
    r, act = _solve(limits, design, env, name)
    assert r.success
    a = act[name]
    # to 1e-6 relative; a zero bound (a length) to 0.1 micrometre
    assert a['extreme'] == pytest.approx(a['limit'], rel=1e-6, abs=1e-7), a
    assert a['multiplier'] > 1e-6, a
    # the documented value: the field of the limits, or the path constraint's bound
    documented = {
        'thrust_max': limits.controls.thrust_max,
        'cavitator_angle_max': limits.controls.cavitator_angle_max,
        'fin_angle_max': limits.controls.fin_angle_max,
        'cavity_clearance': 0.0,
        'fin_immersion': 0.0,
        'planing_depth_ratio': 0.0,
    }.get(name, getattr(limits, name, None))
    assert abs(a['limit']) == pytest.approx(documented, abs=1e-12)  # either side of a +- limit
    # no limit is exceeded anywhere (the reported margins use the same table)
    assert r.path_violation < 1e-7


def test_reported_margins_use_the_limits_in_force():
    limits, design, env = BINDING['max_incidence']
    r, _ = _solve(limits, design, env)
    inc = np.concatenate([r.margins['incidence'], r.margins['sideslip_angle']])
    assert np.abs(inc).max() == pytest.approx(limits.max_incidence, rel=1e-6)
    assert np.abs(r.margins['speed_change']).max() <= limits.speed_band + 1e-9
    # the planing margin is h_p - ratio * R_veh, as documented
    rad = 0.1
    assert np.allclose(
        r.margins['planing_margin'], r.margins['planing_depth'] - limits.planing_depth_ratio * rad
    )


def test_path_rows_and_bounds_scaled_together():
    # one reference per row, applied to the value and to both bounds: the physical bounds in
    # force are exactly the documented ones
    nlp = maneuver_nlp(N)
    rows = path_constraints(LIM)
    k = nlp._g_path.start
    for i, c in enumerate(rows):
        assert np.isclose(nlp._lbg[k + i] * c.ref, c.lower, rtol=1e-12, atol=0.0)
        assert np.isclose(nlp._ubg[k + i] * c.ref, c.upper, rtol=1e-12, atol=0.0)
    assert {c.name for c in rows} >= {'incidence', 'sideslip_angle', 'speed_change'}
    inc = [c for c in rows if c.name == 'incidence'][0]
    assert inc.upper == LIM.max_incidence


def test_the_maneuver_limits_come_from_the_registry():
    # every maneuver-only row is a registry entry, with its expression, and its bound is the
    # ManeuverLimits field the entry names, in the entry's form
    from scmdao.config import registry
    from scmdao.maneuver.path import EXPRESSIONS

    limits = replace(
        DEFAULT_MANEUVER_LIMITS, max_incidence=0.02, speed_band=0.07, max_memory_rotation=0.004
    )
    rows = {c.name: c for c in path_constraints(limits)}
    own = registry.MANEUVER_LIMITS
    assert [q.name for q in own] == list(EXPRESSIONS) == list(rows)[-len(own) :]
    assert (rows['incidence'].lower, rows['incidence'].upper) == (-0.02, 0.02)
    assert (rows['sideslip_angle'].lower, rows['sideslip_angle'].upper) == (-0.02, 0.02)
    assert (rows['speed_change'].lower, rows['speed_change'].upper) == (-0.07, 0.07)
    m = rows['memory_rotation_squared']
    assert (m.lower, m.upper, m.ref) == (-np.inf, 0.004**2, 0.004**2)
    with pytest.raises(ValueError, match='limit_form'):
        registry.Quantity('x', None, 'x', limit_form='cube')
