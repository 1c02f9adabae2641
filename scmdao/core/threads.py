"""
One BLAS and OpenMP thread in every library scmdao computes with, whatever the machine.

A multi-threaded BLAS splits its reductions by thread count, so the last bits of a result
depend on the number of threads: on C-active from the A2 optimum the two paths part at the
fourth SLSQP iteration (trim unknowns of size 1e-18 differ in their fourth digit) and end at
two different local optima, 1578.5 m with 1 thread and 1570.1 m with 2 (docs/model.md,
"Determinism"). scmdao's matrices are small (the largest, the maneuver's KKT matrix, has 2,864
rows), so one thread loses nothing measurable, and every result depends on the input alone.

`single_thread` sets numpy's and scipy's OpenBLAS, CasADi's own OpenBLAS (which IPOPT's MUMPS
uses; threadpoolctl does not know its file name, `CasadiOpenBLASController` does) and the OpenMP
runtimes to one thread, through threadpoolctl. scmdao calls it when imported and after it loads
an IPOPT solver (CasADi loads its plugin libraries on first use); ``OPENBLAS_NUM_THREADS`` and
``OMP_NUM_THREADS`` are set to 1 as well, for libraries loaded later and for subprocesses.
"""

import os

from threadpoolctl import OpenBLASController, ThreadpoolController, register

_ENV = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')


class CasadiOpenBLASController(OpenBLASController):
    """threadpoolctl's OpenBLAS controller for the copy CasADi ships (``libcasadi-tp-openblas``)."""

    filename_prefixes = ('libcasadi-tp-openblas',)


register(CasadiOpenBLASController)


def single_thread():
    """
    Set every loaded BLAS and OpenMP runtime to one thread, and the environment to match.

    Returns
    -------
    list of dict
        threadpoolctl's description of each library it set (``filepath``, ``num_threads``...).
    """
    for name in _ENV:
        os.environ[name] = '1'
    controller = ThreadpoolController()
    controller.limit(limits=1)
    return controller.info()


_after_ipopt = False


def after_ipopt_loaded():
    """
    `single_thread` once, after CasADi has loaded its IPOPT plugin (and with it MUMPS's BLAS).

    Call it after each ``casadi.nlpsol(..., 'ipopt', ...)``; only the first call does anything.
    """
    global _after_ipopt
    if not _after_ipopt:
        single_thread()
        _after_ipopt = True
