"""
SIGINT and SIGTERM stop a run between solver iterations, and no interrupted solve yields a number.

CasADi runs Python's signal handlers inside its solvers (in IPOPT's intermediate callback) and,
when a handler raises, stops the solve and *returns* a result with the status
``NonIpopt_Exception_Thrown`` after printing ``KeyboardInterruptException``: the exception is
swallowed and the run would go on with the interrupted result. `interruptible` therefore

- installs handlers for SIGINT and SIGTERM that record the signal: outside a CasADi call they
  raise `RunInterrupted` at once; inside one they let the call go on, and IPOPT stops at the end of
  its iteration because its iteration callback sees the signal (`scmdao.core.solver_stop`, the
  supported way to stop IPOPT: status ``User_Requested_Stop``);
- wraps every ``casadi.Function`` call while it is active, so that a call made after a signal,
  or one that a signal stopped, raises `RunInterrupted` instead of returning.

- makes ``Driver.record_iteration`` record nothing once a signal was received. OpenMDAO records
  a driver case in the ``__exit__`` of the ``with RecordingDebugging(...)`` block around every
  model evaluation, also when the block ends by an exception: without this, the evaluation that
  the signal stopped would be recorded with the outputs it had not computed and the metadata
  (success flag, message) of the evaluation before it; a map would take that point as done.
  A signal that arrives while a case is recorded is raised once every recorder has it.

`RunInterrupted` derives from ``BaseException`` (as ``KeyboardInterrupt`` does) and not from
``om.AnalysisError``: no driver records it as a failed point and carries on, and no
``except Exception`` catches it. The study and map runners catch it, close the recorder and write
``summary.json`` with ``status: "interrupted"``; the command line exits with 128 + the signal
number (130 for SIGINT, 143 for SIGTERM). A finished run writes its result inside `deferred`:
once its summary says it is complete, a signal may stop what comes after (the plots) but never
rewrites it.
"""

import contextlib
import signal
import threading

import casadi as ca

#: The signals a run stops on.
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(BaseException):  # noqa: N818 (an interrupt, like KeyboardInterrupt)
    """
    A run was stopped by a signal.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    """

    def __init__(self, signum=signal.SIGINT):
        self.signum = int(signum)
        super().__init__(f'interrupted by {signal.Signals(self.signum).name}')

    @property
    def exit_code(self):
        """The exit status of the command line: 128 + the signal number."""
        return 128 + self.signum


class _State:
    signum = None  # the first signal received while active
    depth = 0  # CasADi calls in progress
    active = 0  # nesting of `interruptible`
    deferred = 0  # nesting of `deferred`
    saved = None  # the handlers replaced


_state = _State()


def interrupted():
    """The signal received since the outermost `interruptible` was entered, or None."""
    return _state.signum


def check():
    """Raise `RunInterrupted` if a signal was received."""
    if _state.signum is not None:
        raise RunInterrupted(_state.signum)


def _handler(signum, frame):
    if _state.signum is None:
        _state.signum = signum
    if _state.deferred > 0:
        return  # `deferred` raises at the end of its block
    if _state.depth > 0:
        return  # the solver's iteration callback stops it; `_checked_call` raises on its return
    raise RunInterrupted(_state.signum)


@contextlib.contextmanager
def deferred():
    """
    Run the body to its end even if a signal arrives: the signal is raised after it.

    For what must be written whole once begun (a finished run's summary and what says it is
    final). A signal that arrives in the body raises `RunInterrupted` when the body ends, unless
    the run was stopping already (a signal before the body). Outside `interruptible` it does
    nothing.

    Yields
    ------
    None
    """
    before = _state.signum
    _state.deferred += 1
    try:
        yield
    finally:
        _state.deferred -= 1
    if before is None and _state.deferred == 0:
        check()


_original_call = ca.Function.__call__


def _checked_call(self, *args, **kwargs):
    """``casadi.Function.__call__`` that refuses to start or to return after a signal."""
    check()
    _state.depth += 1
    try:
        out = _original_call(self, *args, **kwargs)
    finally:
        _state.depth -= 1
    check()
    return out


_original_record = None


def _guarded_record(self, *args, **kwargs):
    """``Driver.record_iteration`` that records nothing after a signal, a case whole before."""
    if _state.signum is not None:
        return None
    # every recorder records the case or none does: a signal in the middle is raised after the
    # last (cases.sql and run.log hold the same cases)
    with deferred():
        return _original_record(self, *args, **kwargs)


@contextlib.contextmanager
def interruptible():
    """
    Run the body with SIGINT and SIGTERM turned into `RunInterrupted` (see the module).

    Nested uses share the outermost one's handlers. In a thread other than the main one (where
    Python cannot install signal handlers) it does nothing.

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    outer = _state.active == 0
    if outer:
        _state.signum = None
        _state.saved = {s: signal.signal(s, _handler) for s in SIGNALS}
        ca.Function.__call__ = _checked_call
        _patch_driver(True)
    _state.active += 1
    try:
        yield
    finally:
        _state.active -= 1
        if outer:
            ca.Function.__call__ = _original_call
            _patch_driver(False)
            for s, h in _state.saved.items():
                signal.signal(s, h)
            _state.saved = None
            _state.signum = None


def _patch_driver(on):
    """Install (or remove) `_guarded_record` as ``om.Driver.record_iteration``."""
    global _original_record
    from openmdao.core.driver import Driver

    if on:
        _original_record = Driver.record_iteration
        Driver.record_iteration = _guarded_record
    elif _original_record is not None:
        Driver.record_iteration = _original_record
        _original_record = None
