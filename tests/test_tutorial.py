"""docs/tutorial.md runs as written: every ```python block, in order, in one namespace."""

import os
import re
import shutil
from pathlib import Path

import openmdao.api as om
import pytest

from scmdao.cavity.cavity import cavitation_number, section_radius
from scmdao.config import DEFAULT_ENVIRONMENT
from scmdao.config.registry import CONFIGURATIONAL, by_name
from scmdao.geometry.design import nominal_design
from scmdao.trim.calibration import NOMINAL_RANGE
from scmdao.trim.constraints import EXPRESSIONS

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / 'docs' / 'tutorial.md'
_BLOCK = re.compile(r'^```python[ \t]*\n(.*?)^```[ \t]*$', re.DOTALL | re.MULTILINE)


def python_blocks(text):
    """The ```python blocks of a Markdown text, in order."""
    return [m.group(1) for m in _BLOCK.finditer(text)]


def test_tutorial_blocks_are_found():
    blocks = python_blocks(TUTORIAL.read_text())
    assert len(blocks) >= 10
    # the exercises (section 8) hold no code that has to run
    exercises = TUTORIAL.read_text().split('## 8. Exercises', 1)[1]
    assert python_blocks(exercises) == []


def test_tutorial_runs(tmp_path, monkeypatch):
    monkeypatch.setenv('OPENMDAO_REPORTS', '0')
    shutil.copytree(ROOT / 'cases', tmp_path / 'cases')
    monkeypatch.chdir(tmp_path)
    ns = {'__name__': '__tutorial__'}
    for i, block in enumerate(python_blocks(TUTORIAL.read_text())):
        code = compile(block, f'{TUTORIAL}:block{i + 1}', 'exec')
        exec(code, ns)

    for name in ('tutorial_cases.sql', 'tutorial_n2.html', 'tutorial_history.png'):
        assert (tmp_path / name).is_file(), name
    assert (tmp_path / 'tutorial_n2.html').stat().st_size > 10_000
    assert (tmp_path / 'tutorial_history.png').stat().st_size > 1_000
    # the recorder went where the tutorial says, not into the problem's outputs directory
    assert not (tmp_path / 'a1_reduced_out' / 'tutorial_cases.sql').exists()

    assert ns['nominal_range'] == pytest.approx(NOMINAL_RANGE, rel=1e-3)
    assert ns['result'].success
    assert ns['optimum_range'] > ns['nominal_range'] > 638.0
    assert ns['recorded_range'] == pytest.approx(ns['optimum_range'], rel=1e-12)
    assert ns['failed'] == []
    # the history the plot shows is the recorder's driver cases
    cr = om.CaseReader(str(tmp_path / 'tutorial_cases.sql'))
    assert len(ns['history']) == len(cr.list_cases('driver', recurse=False, out_stream=None))
    assert ns['history'][-1, 1] == pytest.approx(ns['optimum_range'], rel=1e-12)
    assert os.getcwd() == str(tmp_path)

    # section 7: the added constraint is constrained, right and gone again afterwards
    assert ns['new_constraints']['level_trim.fin_station_clearance']['lower'] == 0.0
    d = nominal_design()
    sigma = cavitation_number(d['speed'], DEFAULT_ENVIRONMENT)
    r_fin = section_radius(d['cavitator_diameter'], sigma, d['fin_root_x'])
    assert ns['clearance_value'] == pytest.approx(r_fin - d['radius'], rel=1e-9)
    assert ns['clearance_partials_error'] < 1e-6  # central differences
    assert 'fin_station_clearance' not in by_name(CONFIGURATIONAL)
    assert 'fin_station_clearance' not in EXPRESSIONS
