"""
The stop of a running IPOPT solve: CasADi's iteration callback, asked once an iteration.

IPOPT calls its intermediate callback after every iteration and stops with the status
``User_Requested_Stop`` when the callback says so; CasADi hands that callback to ``nlpsol`` as its
``iteration_callback`` option, a ``casadi.Callback`` whose nonzero value stops the solve. Every
IPOPT solver scmdao builds (the maneuver's, the trim's) takes `stop_option`, which stops it

- once a signal was received under `scmdao.core.interrupt.interruptible` (whose handler records
  the signal and lets the running CasADi call return; its wrapper then raises `RunInterrupted`);
- past the deadline that the calling thread set with `deadline` (the wall-time budget of
  `scmdao.maneuver.solve.maneuver`), whichever thread it is.

The callback's inputs are empty, so that CasADi passes it none of the iterate, and it answers
through its output buffer (``eval_buffer``), so that no matrix is made: a call costs one Python
call, 0.3 % of a maneuver solve's wall time and 0.5 % of a trim's on the nominal (CasADi's own
timing of it, ``t_wall_callback_fun``; docs/drivers.md, "Locks, interrupts and solver bounds").
"""

import contextlib
import threading
import time
from functools import cache

import casadi as ca

from scmdao.core.interrupt import interrupted

_local = threading.local()


class Deadline:
    """
    When the solves of one thread are stopped, and whether one was.

    Parameters
    ----------
    end : float
        ``time.perf_counter()`` at which they are stopped.

    Attributes
    ----------
    end : float
        As given.
    reached : bool
        True once the callback stopped a solve for it.
    """

    def __init__(self, end):
        self.end = float(end)
        self.reached = False


@contextlib.contextmanager
def deadline(end):
    """
    Stop every IPOPT solve that this thread runs in the body at ``time.perf_counter() >= end``.

    Parameters
    ----------
    end : float
        The end, on ``time.perf_counter``'s clock.

    Yields
    ------
    Deadline
        Its ``reached`` says, after the body, whether a solve was stopped for it.
    """
    before = getattr(_local, 'deadline', None)
    _local.deadline = d = Deadline(end)
    try:
        yield d
    finally:
        _local.deadline = before


class _Stop(ca.Callback):
    """The iteration callback: 1 (stop) after a signal or past this thread's deadline, else 0."""

    def __init__(self):
        ca.Callback.__init__(self)
        self.construct('scmdao_stop', {})

    def get_n_in(self):
        """The outputs of ``nlpsol``, as an iteration callback's inputs must be."""
        return ca.nlpsol_n_out()

    def get_n_out(self):
        """One scalar: nonzero stops the solve."""
        return 1

    def get_name_in(self, i):
        """``x``, ``f``, ``g``, ``lam_x``, ``lam_g``, ``lam_p``."""
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        """``stop``."""
        return 'stop'

    def get_sparsity_in(self, i):
        """Empty: CasADi then passes nothing of the iterate (and the callback fits any NLP)."""
        return ca.Sparsity(0, 0)

    def has_eval_buffer(self):
        """True: IPOPT's calls go to `eval_buffer`, which makes no matrix (half the cost)."""
        return True

    def eval_buffer(self, arg, res):
        """
        Write 1 (stop) or 0 (go on) into the output buffer.

        Parameters
        ----------
        arg : list of memoryview
            Empty buffers (see `get_sparsity_in`).
        res : list of memoryview
            The output's buffer (one double).

        Returns
        -------
        int
            0 (no error).
        """
        res[0].cast('d')[0] = _stop_now()
        return 0

    def eval(self, arg):
        """
        Whether to stop the solve, for a call with matrices.

        Parameters
        ----------
        arg : list
            Empty matrices (see `get_sparsity_in`).

        Returns
        -------
        list
            ``[1]`` to stop, ``[0]`` to go on.
        """
        return [_stop_now()]


def _stop_now():
    """1 after a signal or past this thread's `deadline` (marked reached), else 0."""
    if interrupted() is not None:
        return 1
    d = getattr(_local, 'deadline', None)
    if d is not None and time.perf_counter() >= d.end:
        d.reached = True
        return 1
    return 0


@cache
def _stop():
    return _Stop()  # one for every solver; it must live as long as they do


def stop_option():
    """
    The ``nlpsol`` option that lets a signal or a `deadline` stop an IPOPT solve.

    Returns
    -------
    dict
        ``{'iteration_callback': <the callback>}``.
    """
    return {'iteration_callback': _stop()}
