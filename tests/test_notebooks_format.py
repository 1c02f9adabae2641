"""
The committed notebooks are valid, stripped and self-contained (fast tier; they run in
tests/test_notebooks.py, in the integration tier).

Stripped: no outputs, no execution counts, no execution metadata, so that git holds the code
and the text only and a diff shows what changed in them. Self-contained: each has the small
settings switch at its top, compiles, names no path of a particular machine, and is listed in
notebooks/README.md with the way to run it headless.
"""

import ast
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / 'notebooks'
NOTEBOOKS = sorted(FOLDER.glob('*.ipynb'))
EXPECTED = [
    '01_nominal_vehicle.ipynb',
    '02_reduced_set_study.ipynb',
    '03_full_set_drivers_front.ipynb',
    '04_recorder_analysis.ipynb',
    '05_exercises.ipynb',
]
#: Absolute paths of a machine (a home, a work tree, a temporary folder) that no notebook names.
MACHINE_PATH = re.compile(r'(?<![\w.])/(work|tmp|home|root|Users|mnt|opt)/')
SWITCH = "SMALL = os.environ.get('SCMDAO_NOTEBOOK_FULL') != '1'"


def test_the_five_notebooks_are_there():
    assert [p.name for p in NOTEBOOKS] == EXPECTED


@pytest.mark.parametrize('path', NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_valid_and_stripped(path):
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    assert nb.nbformat == 4
    nbformat.validate(nb)
    assert nb.metadata.kernelspec.name == 'python3'
    assert set(nb.metadata) <= {'kernelspec', 'language_info'}, sorted(nb.metadata)
    code = [c for c in nb.cells if c.cell_type == 'code']
    assert code and nb.cells[0].cell_type == 'markdown'
    for k, cell in enumerate(nb.cells):
        where = f'{path.name} cell {k}'
        # no timing, collapsed or scrolled state, widget or tag left by a run
        assert dict(cell.metadata) == {}, (where, dict(cell.metadata))
        if cell.cell_type == 'code':
            assert cell.outputs == [], where
            assert cell.execution_count is None, where


@pytest.mark.parametrize('path', NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_code_is_self_contained(path):
    nb = nbformat.read(path, as_version=4)
    code = [c.source for c in nb.cells if c.cell_type == 'code']
    # the one switch of the small (CI) and full settings, in the first code cell
    assert SWITCH in code[0], path.name
    assert 'SCMDAO_NOTEBOOK_OUT' in code[0] and 'import scmdao.api as sc' in code[0], path.name
    for k, source in enumerate(code):
        tree = ast.parse(source, filename=f'{path.name} code cell {k}')
        # scmdao's plot functions switch matplotlib to Agg, after which plt.show() shows nothing
        # in a notebook: the notebooks show their figures as PNG files (show_png)
        shows = [
            n
            for n in ast.walk(tree)
            if isinstance(n, ast.Call)
            and isinstance(n.func, ast.Attribute)
            and n.func.attr == 'show'
            and isinstance(n.func.value, ast.Name)
            and n.func.value.id == 'plt'
        ]
        assert not shows, f'{path.name} code cell {k} calls plt.show()'
    for k, cell in enumerate(nb.cells):
        hit = MACHINE_PATH.search(cell.source)
        assert hit is None, f'{path.name} cell {k} names a machine path: {hit.group(0)!r}'


def test_readme_lists_every_notebook_and_how_to_run_them():
    text = (FOLDER / 'README.md').read_text()
    for name in EXPECTED:
        assert name in text, name
    assert '--nbmake' in text and 'SCMDAO_NOTEBOOK_FULL=1' in text
