"""
One turn time per design: the maneuver constraint's value depends on the design alone.

At the reference's published designs (SPEC 12) and at designs of the seeded random set, the
Maneuver component evaluated at the end of different paths (a chain of six designs from the
nominal, and one step from each of three neighbours) returns the value of one cold solve, and
five cold starts find the same minimum within 0.2 %. (With warm starts, the chain from the
nominal ended at the reference's A1 design 2.1 % faster than every cold start, on another local
minimum; docs/solver_notes.md 12.5.)
"""

import json
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest

import scmdao.api as sc
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.maneuver.reference_designs import REFERENCE_DESIGNS, reference_design

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = dict(sc.nominal_design())


def _random(k):
    data = json.loads((ROOT / 'benchmarks/data/a2_random_designs.json').read_text())
    return data['designs'][k]


def _component_problem():
    prob = om.Problem(reports=False)
    ivc = prob.model.add_subsystem('design', om.IndepVarComp(), promotes=['*'])
    for n, (units, _) in DESIGN_INPUTS.items():
        ivc.add_output(n, val=NOMINAL[n], units=units)
    prob.model.add_subsystem('maneuver', sc.Maneuver(), promotes=['*'])
    prob.setup()
    return prob


def _along(prob, path):
    """The component's value at the end of a path of designs, evaluated in order."""
    for x in path:
        for n, v in x.items():
            prob.set_val(n, v)
        prob.run_model()
    return float(prob.get_val('maneuver_time')[0])


def _chain(a, b, steps):
    """Designs from a to b in equal steps, ending at b itself (not at a rounded sum)."""
    return [{k: a[k] + (b[k] - a[k]) * j / steps for k in a} for j in range(steps)] + [b]


def _neighbour(x, rng):
    """A design that trims in level flight, within about 2 % of x in each design variable."""
    while True:
        near = dict(x)
        for k in sc.DESIGN_VARIABLES:
            near[k] = x[k] * (1.0 + 0.02 * rng.standard_normal())
        try:
            sc.trim(sc.make_design(near))
            return near
        except ValueError:  # not a valid design, or no level trim (TrimError)
            continue


def _check_one_turn_time(design):
    d = sc.make_design(design)
    x = dict(d.as_dict())
    cold = sc.maneuver(d)
    five = sc.maneuver(d, starts=5)
    assert five.time == pytest.approx(cold.time, rel=2e-3)
    values = [_along(_component_problem(), _chain(NOMINAL, x, 6))]
    rng = np.random.default_rng(20261218)
    for _ in range(3):
        values.append(_along(_component_problem(), [_neighbour(x, rng), x]))
    # the component returns J* = T* + the control-smoothing term of the same cold solve
    assert values == pytest.approx([cold.objective] * 4, rel=1e-9)
    return cold.time, five.time


@pytest.mark.integration
@pytest.mark.parametrize('name', ['A1', 'A2'])
def test_one_turn_time_at_the_reference_designs(name):
    _check_one_turn_time(reference_design(name))


@pytest.mark.slow
@pytest.mark.parametrize(
    'design',
    [reference_design(n) for n in REFERENCE_DESIGNS] + [_random(k) for k in (0, 1, 3, 4, 5)],
    ids=[*REFERENCE_DESIGNS, 'random0', 'random1', 'random3', 'random4', 'random5'],
)
def test_one_turn_time_at_ten_designs(design):
    _check_one_turn_time(design)
