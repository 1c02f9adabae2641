"""
The MPI extra installs exactly the versions it pins, whatever has been released since.

scripts/check_mpi_pins.py resolves scripts/install_mpi.sh's install and PETSc build against an
empty download folder (from the package index, as a fresh machine does; nothing is built or
read from a wheel cache) and fails on any package or version that the constraints file does not
pin. These need the package index.
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PINS = ROOT / 'scripts' / 'mpi-constraints.txt'
pytestmark = pytest.mark.integration


def _check(pins):
    return subprocess.run(
        [sys.executable, str(ROOT / 'scripts' / 'check_mpi_pins.py'), str(pins)],
        capture_output=True,
        text=True,
        timeout=900,
    )


def test_every_package_the_mpi_install_resolves_is_pinned():
    p = _check(PINS)
    assert p.returncode == 0, p.stdout + p.stderr
    # the build's own dependency: petsc4py's backend asks for petsc>=3.26,<3.27
    assert 'petsc        3.26.1       pinned 3.26.1' in p.stdout
    for name in ('mpich', 'mpi4py', 'petsc4py', 'cython', 'numpy', 'setuptools', 'patchelf'):
        assert f'check_mpi_pins: {name} ' in p.stdout, name


def test_the_check_fails_when_the_petsc_pin_is_removed(tmp_path):
    lines = [ln for ln in PINS.read_text().splitlines() if not ln.startswith('petsc==')]
    pins = tmp_path / 'constraints.txt'
    pins.write_text('\n'.join(lines) + '\n')
    p = _check(pins)
    assert p.returncode == 1
    assert 'petsc ' in p.stderr and 'is not pinned' in p.stderr
