"""Case files are validated before any analysis, with errors that name the key."""

import pytest

from scmdao.problem.case import CaseError, case_from_dict, load_case

BASE = {'design_variables': {'speed': {'lower': 76.0, 'upper': 200.0}}}


def _case(**top):
    data = {**BASE, **top}
    return case_from_dict(data)


def test_shipped_cases_load():
    from pathlib import Path

    for path in sorted(Path('cases').glob('*.toml')):
        case = load_case(path)
        assert case.name == path.stem
        for k, (lo, hi) in case.bounds.items():
            assert lo <= case.design[k] <= hi


@pytest.mark.parametrize(
    'data, words',
    [
        ({'speedd': 1}, ['speedd', 'allowed']),
        ({'design': {'speed': -3.0}}, ['design.speed', '-3.0', '> 0']),
        ({'design': {'radius': 'big'}}, ['design.radius', 'number']),
        ({'design': {'fin_root_x': 0.5}}, ['fin_root_x', '0.5', 'L_cone']),
        (
            {'design_variables': {'speed': {'lower': 90.0, 'upper': 80.0}}},
            ['design_variables.speed', 'lower 90.0 > upper 80.0'],
        ),
        (
            {'design_variables': {'speed': {'lower': -1.0, 'upper': 80.0}}},
            ['design_variables.speed.lower', '> 0'],
        ),
        (
            {'design_variables': {'speed': {'lower': 80.0, 'upper': 90.0}}},
            ['design.speed = 78.0', 'outside its bounds [80.0, 90.0]'],
        ),
        (
            {'design_variables': {'speed': {'lower': 70.0}}},
            ['design_variables.speed.upper', 'missing'],
        ),
        ({'design_variables': {'mass': {'lower': 1.0, 'upper': 2.0}}}, ['mass', 'allowed']),
        ({'design_variables': {}}, ['at least one']),
        ({'constraints': {'turn': {'load_factor': 0.5}}}, ['load_factor', '>= 1']),
        ({'constraints': {'maneuver': {'max_time': 0.0}}}, ['max_time', '> 0']),
        ({'constraints': {'mass': [160.0, 140.0]}}, ['constraints.mass', 'lower']),
        ({'constraints': {'cone_length_ratio': [0.1, 1.5]}}, ['cone_length_ratio', '(0, 1)']),
        ({'driver': {'name': 'NEWTON'}}, ['driver.name', 'NEWTON', 'SLSQP']),
        ({'driver': {'maxiter': 0}}, ['driver.maxiter', '>= 1']),
        ({'driver': {'name': 'RandomRestart', 'radius': 0.0}}, ['driver.radius', '> 0']),
        ({'driver': {'name': 'RandomRestart', 'radius': -0.2}}, ['driver.radius', '-0.2']),
        ({'driver': {'radius': 0.2}}, ['RandomRestart', 'SLSQP']),
        ({'driver': {'name': 'RandomRestart', 'max_samples': 0}}, ['max_samples', '>= 1']),
        ({'environment': {'depth': -1.0}}, ['depth', '-1.0']),
        ({'environment': {'cavity_pressure': 2e6}}, ['cavity_pressure', 'ambient']),
    ],
)
def test_bad_case_is_refused_with_the_key(data, words):
    merged = {**BASE, **data}
    with pytest.raises(CaseError) as err:
        case_from_dict(merged)
    for w in words:
        assert w in str(err.value)


def test_bad_toml_names_the_file(tmp_path):
    p = tmp_path / 'broken.toml'
    p.write_text('[design\nspeed = 78')
    with pytest.raises(CaseError, match='broken.toml.*not valid TOML'):
        load_case(p)
    with pytest.raises(CaseError, match='does not exist'):
        load_case(tmp_path / 'missing.toml')
