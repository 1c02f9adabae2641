"""
The MPI world of a run, if it has one, and the vectors OpenMDAO needs on it.

OpenMDAO asks for a distributed vector class (``PETScVector``, from petsc4py) whenever a
problem's communicator has more than one rank, but builds one only for a system whose own
communicator spans several ranks. scmdao's parallel drivers put one model copy on each rank
(``procs_per_model = 1``), so no vector ever crosses a rank: there `setup_problem` passes
`SingleRankVector`, and MPI runs need mpi4py and an MPI, not PETSc. A model copy on several
ranks (``procs_per_model > 1``) needs PETSc (``scripts/install_mpi.sh --petsc``).
"""

import openmdao.api as om
from openmdao.utils.mpi import MPI

from scmdao.core.errors import InputError


def world_comm():
    """
    The world communicator when the run is on more than one MPI process.

    Returns
    -------
    MPI.Comm or None
        ``MPI.COMM_WORLD`` under ``mpiexec -n K`` with K > 1; None for a serial run.
    """
    if MPI is not None and MPI.COMM_WORLD.size > 1:
        return MPI.COMM_WORLD
    return None


class SingleRankVector(om.DefaultVector):
    """
    The distributed vector class of a problem whose model copies each live on one rank.

    OpenMDAO never builds it there; if it does, a system spans several ranks, which needs
    PETSc, and the error says so.
    """

    distributed = True

    def __init__(self, *args, **kwargs):
        raise InputError(
            'a model copy spans more than one MPI rank, which needs PETSc (petsc4py); '
            'use procs_per_model = 1 or install it with scripts/install_mpi.sh --petsc'
        )


def have_petsc():
    """
    Whether OpenMDAO has PETSc's distributed vectors (petsc4py is installed).

    Returns
    -------
    bool
        True if ``om.PETScVector`` could be imported.
    """
    return om.PETScVector is not None


def check_procs_per_model(procs_per_model):
    """
    Refuse model copies on several ranks when PETSc is not installed.

    Parameters
    ----------
    procs_per_model : int
        MPI ranks per model copy.

    Raises
    ------
    InputError
        If ``procs_per_model > 1`` without petsc4py.
    """
    if procs_per_model > 1 and not have_petsc():
        raise InputError(
            f'procs_per_model = {procs_per_model} puts a model copy on several MPI ranks, which '
            'needs PETSc (petsc4py, not installed); use 1, or install it with '
            'scripts/install_mpi.sh --petsc'
        )


def setup_problem(prob, **kwargs):
    """
    ``prob.setup(**kwargs)``, with `SingleRankVector` as the distributed vector class without PETSc.

    Parameters
    ----------
    prob : om.Problem
        The problem.
    **kwargs
        Further keywords of ``om.Problem.setup``.

    Returns
    -------
    om.Problem
        The set-up problem.
    """
    if not have_petsc():
        kwargs.setdefault('distributed_vector_class', SingleRankVector)
    return prob.setup(**kwargs)
