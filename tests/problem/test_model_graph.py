"""The model graph of every case: geometry and cavity feed the trims and the maneuver."""

from pathlib import Path

import pytest

from scmdao.config import registry
from scmdao.problem.builder import build_problem
from scmdao.problem.case import load_case

CASES = sorted((Path(__file__).resolve().parents[2] / 'cases').glob('*.toml'))


def _sources(prob):
    """Absolute input name -> absolute source name of a set-up problem."""
    model = prob.model
    names = model.list_inputs(out_stream=None, return_format='dict')
    return {tgt: model.get_source(tgt) for tgt in names}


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
        for q in registry.COUPLINGS:
            assert src[f'maneuver.{q.name}'] == f'{q.component}.{q.name}'
    assert src['performance.thrust'] == f'{registry.LEVEL_TRIM}.unknowns.thrust'
