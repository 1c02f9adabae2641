#!/usr/bin/env bash
# Install the MPI extra of scmdao into a virtual environment: an MPI (the mpich wheel), mpi4py,
# and PETSc's petsc4py built against that MPI, which OpenMDAO needs for any run on more than one
# process.
#
#   scripts/install_mpi.sh [VENV]        (default .venv)
#
# PETSc has no binary wheel on PyPI: the first run builds petsc and petsc4py from source (about
# 12 minutes on 2 cores) into a wheel cache, $SCMDAO_WHEEL_CACHE (default ~/.cache/scmdao/wheels);
# every later run, in any checkout, installs those wheels in seconds. The build needs a C
# compiler and BLAS/LAPACK (Debian: libopenblas-dev liblapack-dev, installed here if missing
# and run as root). PETSc must be built with the MPI that mpi4py uses: a PETSc configured
# without MPI imports, but fails on 2 ranks ("error code 98"), so the build runs with the
# venv's mpicc first on PATH.
set -euo pipefail
VENV=$(cd "${1:-.venv}" && pwd)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WHEELS=${SCMDAO_WHEEL_CACHE:-$HOME/.cache/scmdao/wheels}
PETSC_VERSION=3.26.1
PIP="$VENV/bin/pip"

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

"$PIP" install -q mpich 'mpi4py>=4'
mkdir -p "$WHEELS"
PY=$("$VENV/bin/python" -c 'import sys; print(f"cp{sys.version_info[0]}{sys.version_info[1]}")')
if ! ls "$WHEELS"/petsc-$PETSC_VERSION-*.whl "$WHEELS"/petsc4py-$PETSC_VERSION-$PY-*.whl >/dev/null 2>&1; then
    echo "install_mpi: building PETSc $PETSC_VERSION and petsc4py against mpich (once; about 12 min)"
    start=$(date +%s)
    PATH="$VENV/bin:$PATH" MPICC="$VENV/bin/mpicc" \
        "$PIP" wheel -q --no-cache-dir --find-links "$WHEELS" -w "$WHEELS" petsc4py==$PETSC_VERSION
    echo "install_mpi: built in $(( $(date +%s) - start )) s; cached in $WHEELS"
fi
# exactly the cached wheels (a petsc of the same version built without MPI may be installed)
"$PIP" install -q --no-deps --force-reinstall "$WHEELS"/petsc-$PETSC_VERSION-*.whl \
    "$WHEELS"/petsc4py-$PETSC_VERSION-$PY-*.whl
"$PIP" install -q --find-links "$WHEELS" -e "$ROOT[mpi]"

# libpetsc finds libmpi through the run path of the venv it was built in; point it at this
# venv's (the mpich wheel's libmpi is in VENV/lib), so that cached wheels work in any checkout
"$PIP" install -q patchelf
LIBPETSC=$("$VENV/bin/python" -c "import petsc, glob, os; print(sorted(glob.glob(os.path.join(petsc.get_petsc_dir(), 'lib', 'libpetsc.so.*.*')))[-1])")
"$VENV/bin/patchelf" --set-rpath "$VENV/lib" "$LIBPETSC"

# the check that matters: a PETSc vector across 2 ranks (a PETSc without MPI fails here)
OPENMDAO_REPORTS=0 "$VENV/bin/mpiexec" -n 2 "$VENV/bin/python" -c "
from mpi4py import MPI
from petsc4py import PETSc
v = PETSc.Vec().createMPI(4, comm=PETSc.COMM_WORLD)
assert PETSc.COMM_WORLD.getSize() == 2 == MPI.COMM_WORLD.size, 'PETSc is not using the MPI'
if MPI.COMM_WORLD.rank == 0:
    print('install_mpi: mpi4py', MPI.Get_library_version().splitlines()[0].strip(),
          '+ PETSc', '.'.join(map(str, PETSc.Sys.getVersion())), 'on 2 ranks: ok')
"
