#!/usr/bin/env bash
# Install the MPI extra of scmdao into a virtual environment, at the versions pinned in
# scripts/mpi-constraints.txt:
#
#   scripts/install_mpi.sh [VENV]            MPI (the mpich wheel) and mpi4py, in seconds
#   scripts/install_mpi.sh --petsc [VENV]    also PETSc and petsc4py, built from source once
#
# (default VENV: .venv). Every MPI run of scmdao puts one model copy on each rank, and needs no
# PETSc (scmdao.core.parallel). PETSc is needed only for a model copy spanning several ranks
# (`scmdao map --procs-per-model K`, K > 1). It has no binary wheel on PyPI for Python 3.11: the
# first --petsc run builds petsc and petsc4py into a wheel cache, $SCMDAO_WHEEL_CACHE (default
# ~/.cache/scmdao/wheels), about 31 minutes on 2 cores; every later run, in any checkout, installs
# those wheels in seconds. A cache built from other pins is rebuilt, never used. The build needs a
# C compiler and BLAS/LAPACK (Debian: libopenblas-dev liblapack-dev, installed here if missing and
# run as root), and runs with the venv's mpicc first on PATH: a PETSc configured without MPI
# imports, but fails on 2 ranks ("error code 98").
set -euo pipefail
WITH_PETSC=0
if [ "${1:-}" = "--petsc" ]; then
    WITH_PETSC=1
    shift
fi
VENV=$(cd "${1:-.venv}" && pwd)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PINS="$ROOT/scripts/mpi-constraints.txt"
PIP="$VENV/bin/pip"
pin() { sed -n "s/^$1==\([^ ]*\).*/\1/p" "$PINS"; }

"$PIP" install -q -c "$PINS" mpich mpi4py

if [ "$WITH_PETSC" = 1 ]; then
    need_blas() {
        for pkg in libopenblas-dev liblapack-dev; do
            dpkg -s "$pkg" >/dev/null 2>&1 || return 0
        done
        return 1
    }
    if command -v dpkg >/dev/null && need_blas; then
        if [ "$(id -u)" = 0 ]; then
            echo "install_mpi: installing libopenblas-dev liblapack-dev (PETSc needs BLAS/LAPACK)"
            apt-get install -y -q libopenblas-dev liblapack-dev >/dev/null 2>&1 || {
                apt-get update -q >/dev/null  # a machine without package lists yet
                apt-get install -y -q libopenblas-dev liblapack-dev >/dev/null
            }
        else
            echo "install_mpi: PETSc needs BLAS/LAPACK: sudo apt-get install libopenblas-dev liblapack-dev" >&2
            exit 1
        fi
    fi
    WHEELS=${SCMDAO_WHEEL_CACHE:-$HOME/.cache/scmdao/wheels}
    PETSC_VERSION=$(pin petsc)
    PETSC4PY_VERSION=$(pin petsc4py)
    PY=$("$VENV/bin/python" -c 'import sys; print(f"cp{sys.version_info[0]}{sys.version_info[1]}")')
    # the cache is used only if it was built from exactly these pins
    STAMP="$WHEELS/petsc.pins.sha256"
    WANT=$(sha256sum "$PINS" | cut -d' ' -f1)
    PETSC_WHL=$(ls "$WHEELS"/petsc-"$PETSC_VERSION"-*.whl 2>/dev/null | head -1 || true)
    PETSC4PY_WHL=$(ls "$WHEELS"/petsc4py-"$PETSC4PY_VERSION"-"$PY"-*.whl 2>/dev/null | head -1 || true)
    if [ -z "$PETSC_WHL" ] || [ -z "$PETSC4PY_WHL" ] || [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ]; then
        echo "install_mpi: building PETSc $PETSC_VERSION and petsc4py $PETSC4PY_VERSION against mpich (once; about 31 min on 2 cores)"
        start=$(date +%s)
        mkdir -p "$WHEELS"
        BUILD=$(mktemp -d "$WHEELS/.build.XXXXXX")
        trap 'rm -rf "$BUILD"' EXIT
        # petsc first, then petsc4py against it: its build environment takes that wheel, and
        # PIP_CONSTRAINT pins every package the isolated build environments install
        export PIP_CONSTRAINT="$PINS"
        PATH="$VENV/bin:$PATH" MPICC="$VENV/bin/mpicc" \
            "$PIP" wheel -q --no-cache-dir --no-deps -w "$BUILD" "petsc==$PETSC_VERSION"
        PATH="$VENV/bin:$PATH" MPICC="$VENV/bin/mpicc" \
            "$PIP" wheel -q --no-cache-dir --no-deps --find-links "$BUILD" -w "$BUILD" \
            "petsc4py==$PETSC4PY_VERSION"
        unset PIP_CONSTRAINT
        PETSC_WHL=$(ls "$BUILD"/petsc-"$PETSC_VERSION"-*.whl)
        PETSC4PY_WHL=$(ls "$BUILD"/petsc4py-"$PETSC4PY_VERSION"-"$PY"-*.whl)
        # replace the cached wheels only now that both are built
        rm -f "$WHEELS"/petsc-*.whl "$WHEELS"/petsc4py-*.whl "$STAMP"
        mv "$PETSC_WHL" "$PETSC4PY_WHL" "$WHEELS"/
        PETSC_WHL="$WHEELS/$(basename "$PETSC_WHL")"
        PETSC4PY_WHL="$WHEELS/$(basename "$PETSC4PY_WHL")"
        echo "$WANT" > "$STAMP"
        echo "install_mpi: built in $(( $(date +%s) - start )) s; cached in $WHEELS"
    fi
    # exactly the cached wheels (a petsc of the same version built without MPI may be installed),
    # and petsc4py's one other dependency at its pin
    "$PIP" install -q -c "$PINS" numpy
    "$PIP" install -q --no-deps --force-reinstall "$PETSC_WHL" "$PETSC4PY_WHL"
    "$PIP" install -q -c "$PINS" patchelf
    # libpetsc finds libmpi through the run path of the venv it was built in; point it at this
    # venv's (the mpich wheel's libmpi is in VENV/lib), so that cached wheels work in any checkout
    LIBPETSC=$("$VENV/bin/python" -c "import petsc, glob, os; print(sorted(glob.glob(os.path.join(petsc.get_petsc_dir(), 'lib', 'libpetsc.so.*.*')))[-1])")
    "$VENV/bin/patchelf" --set-rpath "$VENV/lib" "$LIBPETSC"
fi

# the check that matters: 2 ranks of this venv's MPI (and a PETSc vector across them with --petsc;
# a PETSc without MPI fails there)
OPENMDAO_REPORTS=0 WITH_PETSC=$WITH_PETSC "$VENV/bin/mpiexec" -n 2 "$VENV/bin/python" -c "
import os
from mpi4py import MPI
assert MPI.COMM_WORLD.size == 2, 'mpiexec did not start 2 ranks of this MPI'
what = ''
if os.environ['WITH_PETSC'] == '1':
    from petsc4py import PETSc
    v = PETSc.Vec().createMPI(4, comm=PETSc.COMM_WORLD)
    assert PETSc.COMM_WORLD.getSize() == 2, 'PETSc is not using the MPI'
    what = ' + PETSc ' + '.'.join(map(str, PETSc.Sys.getVersion()))
if MPI.COMM_WORLD.rank == 0:
    print('install_mpi: mpi4py', MPI.Get_library_version().splitlines()[0].strip() + what,
          'on 2 ranks: ok')
"
