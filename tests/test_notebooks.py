"""
The notebooks of notebooks/ run top to bottom, as a student runs them (integration tier).

nbmake runs them in a pytest process of its own, so that this suite's options, fixtures and
collection never reach the notebooks, and the notebooks are collected only here: the suite's
`testpaths` are `tests/` and nbmake collects nothing without `--nbmake`. Each notebook runs in a
fresh kernel of this interpreter in its small settings (`SCMDAO_NOTEBOOK_FULL` unset), with its
outputs in a temporary folder (`SCMDAO_NOTEBOOK_OUT`); the notebooks assert their own numbers (the
nominal thrust and turn time, the studies' optima), so a model that drifts fails here.
"""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / 'notebooks').glob('*.ipynb'))
#: Bound on the whole run (s): the five take 225 s of CPU, 4 to 7 min on this 2-core machine.
TIMEOUT = 1800
#: Bound on one cell (s), nbmake's ``--nbmake-timeout``.
CELL_TIMEOUT = 600


def _tree(folder):
    files = (p for p in folder.rglob('*') if '__pycache__' not in p.parts)
    return sorted(str(p.relative_to(folder)) for p in files)


@pytest.mark.integration
def test_notebooks_run_top_to_bottom(tmp_path):
    assert len(NOTEBOOKS) == 5, NOTEBOOKS
    out = tmp_path / 'out'
    env = dict(os.environ)
    env.pop('SCMDAO_NOTEBOOK_FULL', None)  # CI runs the small settings
    env.update(
        SCMDAO_NOTEBOOK_OUT=str(out),
        OPENMDAO_REPORTS='0',
        # the kernel of this interpreter, not one of the user's own kernel specs or profiles
        JUPYTER_DATA_DIR=str(tmp_path / 'jupyter'),
        IPYTHONDIR=str(tmp_path / 'ipython'),
    )
    before = _tree(ROOT / 'notebooks')
    command = [
        sys.executable,
        '-m',
        'pytest',
        '-q',
        '-p',
        'no:cacheprovider',
        '--nbmake',
        f'--nbmake-timeout={CELL_TIMEOUT}',
        *(str(p.relative_to(ROOT)) for p in NOTEBOOKS),
    ]
    start = time.monotonic()
    run = subprocess.run(
        command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=TIMEOUT
    )
    wall = time.monotonic() - start
    report = f'{run.stdout[-20000:]}\n{run.stderr[-4000:]}'
    assert run.returncode == 0, report
    assert f'{len(NOTEBOOKS)} passed' in run.stdout, report
    print(f'{len(NOTEBOOKS)} notebooks in {wall:.0f} s')

    # every output went into the output folder, one subfolder per notebook, and nothing into
    # the repository's notebooks/ folder
    assert _tree(ROOT / 'notebooks') == before
    assert {p.name for p in out.iterdir()} == {p.stem for p in NOTEBOOKS}
    assert (out / '01_nominal_vehicle' / 'maneuver.png').stat().st_size > 10_000
    assert (out / '02_reduced_set_study' / 'b_active' / 'summary.json').is_file()
    assert (out / '03_full_set_drivers_front' / 'front' / 'front.json').is_file()
