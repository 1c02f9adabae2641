"""The MPI world of a run, if it has one."""

from openmdao.utils.mpi import MPI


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
