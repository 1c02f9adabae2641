"""
The model graph of every case: geometry and cavity feed the study's trims; the NLPs take the design.

The maneuver and a map's trims solve NLPs whose parameters are the design: they evaluate the mass
model and the cavity inside and take no coupling input (no data path the derivatives do not
follow). What makes that honest is checked here: their internal evaluation is the geometry and
cavity components'.
"""

from pathlib import Path

import casadi as ca
import numpy as np
import openmdao.api as om
import pytest

from scmdao.cavity.cavity_comp import Cavity
from scmdao.config import registry
from scmdao.config.environment import DEFAULT_ENVIRONMENT
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.maps.model import build_map_problem
from scmdao.problem.builder import build_problem
from scmdao.problem.case import load_case

CASES = sorted((Path(__file__).resolve().parents[2] / 'cases').glob('*.toml'))
COUPLINGS = {q.name for q in registry.COUPLINGS}


def _sources(prob):
    """Absolute input name -> absolute source name of a set-up problem."""
    model = prob.model
    names = model.list_inputs(out_stream=None, return_format='dict')
    return {tgt: model.get_source(tgt) for tgt in names}


def _inputs_of(src, system):
    """The relative names of a top-level system's inputs."""
    return {t.split('.')[-1] for t in src if t.split('.')[0] == system}


@pytest.mark.parametrize('path', CASES, ids=[p.stem for p in CASES])
def test_couplings_are_connected(path):
    case = load_case(path)
    prob = build_problem(case, driver=False)
    src = _sources(prob)
    trims = [registry.LEVEL_TRIM] + ([registry.TURN_TRIM] if case.turn_load_factor else [])
    for group in trims:
        for q in registry.MASS_PROPERTIES:
            assert src[f'{group}.trim.{q.name}'] == f'geometry.{q.name}'
        assert src[f'{group}.trim.cavitation_number'] == 'cavity.cavitation_number'
    if case.maneuver is not None:
        # the design alone: the maneuver's NLP evaluates the mass model and the cavity itself
        assert not _inputs_of(src, 'maneuver') & COUPLINGS
        for n in DESIGN_INPUTS:
            assert src[f'maneuver.{n}'] != f'geometry.{n}'
    assert src['performance.thrust'] == f'{registry.LEVEL_TRIM}.unknowns.thrust'


def test_a_map_s_solves_take_the_design_alone():
    case = load_case(next(p for p in CASES if p.stem == 'c_active'))
    prob = build_map_problem(
        case, 'fin_span', [0.15, 0.2], 'speed', [78.0, 80.0], name='test_model_graph_map'
    )
    prob.final_setup()
    src = _sources(prob)
    for system in (registry.LEVEL_TRIM, registry.TURN_TRIM, 'maneuver'):
        inputs = _inputs_of(src, system)
        assert set(DESIGN_INPUTS) <= inputs, system
        assert not inputs & COUPLINGS, system
    assert src['performance.mass'] == 'geometry.mass'


def _designs():
    """The nominal and two designs far from it, inside the studies' bounds."""
    nom = nominal_design()
    return [
        dict(nom),
        dict(nom, cavitator_diameter=0.05, radius=0.07, length=3.6, cone_length=0.5, speed=110.0),
        dict(nom, fin_span=0.24, fin_root_x=4.3, length=4.45, cone_length=3.9, aft_length=0.4),
    ]


@pytest.mark.parametrize('design', _designs(), ids=['nominal', 'short', 'long'])
def test_the_nlps_evaluate_the_couplings_as_the_model_does(design):
    # what the geometry and cavity components output ...
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('geometry', GeometryMass(), promotes=['*'])
    prob.model.add_subsystem('cavity', Cavity(environment=DEFAULT_ENVIRONMENT), promotes=['*'])
    prob.setup()
    inputs = {m['prom_name'] for m in prob.model.get_io_metadata(iotypes='input').values()}
    for n in inputs & set(DESIGN_INPUTS):
        prob.set_val(n, design[n])
    prob.run_model()
    # ... and what the NLPs' symbolic vehicle (design as parameters, no coupling given) evaluates
    names = list(DESIGN_INPUTS)
    p = ca.SX.sym('p', len(names))
    veh = Vehicle({n: p[i] for i, n in enumerate(names)}, env=DEFAULT_ENVIRONMENT)
    exprs = [getattr(veh, q.name) for q in registry.MASS_PROPERTIES] + [veh.sigma(veh.speed)]
    internal = ca.Function('couplings', [p], exprs)([design[n] for n in names])
    for q, value in zip(registry.COUPLINGS, internal, strict=True):
        got = float(prob.get_val(q.name)[0])
        assert float(value) == pytest.approx(got, rel=1e-13, abs=0.0), q.name
    assert np.isfinite(float(prob.get_val('mass')[0]))
