"""
scmdao: configuration optimization of a supercavitating underwater vehicle with OpenMDAO.

Use the public namespace ``import scmdao.api as sc``; the command line is ``scmdao --help``.
"""

__version__ = '0.1.0'

import os as _os

# scmdao stops a run on SIGINT and SIGTERM itself (scmdao.core.interrupt: every recorded case is
# kept). PETSc, which OpenMDAO loads when mpi4py and petsc4py are installed, would otherwise
# install its own handlers when it starts and abort the process on SIGTERM.
if '-no_signal_handler' not in _os.environ.get('PETSC_OPTIONS', ''):
    _os.environ['PETSC_OPTIONS'] = (
        _os.environ.get('PETSC_OPTIONS', '') + ' -no_signal_handler'
    ).strip()

# every result depends on the input alone, not on the machine's BLAS thread count
# (scmdao.core.threads)
from scmdao.core.threads import single_thread as _single_thread  # noqa: E402

_single_thread()
