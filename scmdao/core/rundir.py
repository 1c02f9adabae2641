"""
A run's output directory: one run at a time in it, and a run continued in it.

One run per directory: the lock file ``DIR/.scmdao.lock``. A run takes the lock before it
touches anything in its directory (``os.open`` with ``O_CREAT | O_EXCL``: of two runs that start
at once, one creates the file and the other finds it). The file holds the owner's pid, host,
start time and command, so that a second run is refused with a message naming the first. A lock
left by a run that died (SIGKILL, a crash) names a pid that no longer exists on this host: the
next run takes it over and says so.

A run continued (``--resume``, a study's or a map's): the recorder of the interrupted run is
checked to be of this case and kind of run, and kept under the first free name
``DIR/cases.part<k>.sql`` (`keep_as_part`); the continued run records into a new
``DIR/cases.sql``, so that no recorded case is lost. A study starts its driver from the last
successful case recorded (`resume_start`, `set_start`); a map evaluates the grid points its
parts do not hold (`scmdao.maps.run`).
"""

import contextlib
import json
import os
import socket
import sys
import time
from pathlib import Path

import numpy as np

from scmdao.core.errors import InputError

LOCK_NAME = '.scmdao.lock'


class DirectoryLocked(InputError):
    """Another run owns the output directory."""


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read(path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def acquire(directory, command=None, option='--out'):
    """
    Take the lock of a run directory (created if needed).

    Parameters
    ----------
    directory : str or Path
        The run directory.
    command : str or None
        What is running (default the process's command line).
    option : str
        The option that named the directory, for messages.

    Returns
    -------
    Path
        The lock file (remove it with `release`).

    Raises
    ------
    DirectoryLocked
        If a live run holds it.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    path = d / LOCK_NAME
    info = {
        'pid': os.getpid(),
        'host': socket.gethostname(),
        'started': time.strftime('%Y-%m-%d %H:%M:%S'),
        'command': command or ' '.join(sys.argv),
    }
    for _ in range(3):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            old = _read(path)
            if old is None:
                # being written by a run that has just created it, or garbage: look again
                time.sleep(0.2)
                old = _read(path)
            if old is not None and old.get('host') == info['host'] and not _alive(old['pid']):
                print(
                    f'scmdao: notice: taking over the lock of {str(d)!r} left by pid '
                    f'{old["pid"]} (no longer running; started {old.get("started")})',
                    file=sys.stderr,
                )
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
                continue
            if old is None:
                raise DirectoryLocked(
                    f'{option} {str(d)!r} is locked by {str(path)!r} (unreadable); if no run '
                    f'uses it, remove that file'
                ) from None
            raise DirectoryLocked(
                f'{option} {str(d)!r} is in use by another run: pid {old["pid"]} on '
                f'{old.get("host")}, started {old.get("started")}: {old.get("command")}; wait '
                f'for it or choose another {option}'
            ) from None
        try:
            with os.fdopen(fd, 'w') as f:
                json.dump(info, f)
        except OSError:  # a full disk: leave no empty lock that would refuse the next run
            path.unlink()
            raise
        return path
    raise DirectoryLocked(f'{option} {str(d)!r}: could not take the lock {str(path)!r}')


def release(path):
    """Remove a lock file taken by `acquire` (if it is still this process's)."""
    if path is None:
        return
    path = Path(path)
    old = _read(path)
    if old is not None and old.get('pid') == os.getpid():
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


@contextlib.contextmanager
def locked(directory, comm=None, command=None, option='--out'):
    """
    Hold the lock of a run directory for the body (under MPI: rank 0 holds it for all).

    Parameters
    ----------
    directory : str or Path
        The run directory.
    comm : MPI.Comm or None
        The run's communicator.
    command : str or None
        What is running.
    option : str
        The option that named the directory.

    Yields
    ------
    Path or None
        The lock file (None on other ranks).
    """
    path, err = None, None
    if comm is None or comm.rank == 0:
        try:
            path = acquire(directory, command, option)
        except DirectoryLocked as e:
            err = e
    if comm is not None:
        err = comm.bcast(err, root=0)
    if err is not None:
        raise err
    try:
        yield path
    finally:
        release(path)


def keep_as_part(out):
    """
    Keep the recorder of an interrupted run: rename it to the first free part.

    Parameters
    ----------
    out : Path
        The run directory: ``out/cases.sql`` (or its per-rank files ``cases.sql_<rank>``)
        become ``out/cases.part<k>.sql`` (``cases.part<k>.sql_<rank>``).

    Returns
    -------
    str
        The part's name, ``cases.part<k>.sql``.
    """
    k = 1
    while any(out.glob(f'cases.part{k}.sql*')):
        k += 1
    part = f'cases.part{k}.sql'
    for f in sorted(out.glob('cases.sql*')):
        f.rename(out / (part + f.name[len('cases.sql') :]))
    return part


def last_recorded_design(path):
    """
    The design variables of the last successful driver case of a recorder file.

    Parameters
    ----------
    path : str or Path
        The recorder file.

    Returns
    -------
    tuple
        The case's name and its design variables (unscaled).

    Raises
    ------
    InputError
        If the file holds no successful driver case.
    """
    from scmdao.core.recording import open_reader  # (OpenMDAO: not for the lock alone)

    cr = open_reader(path, '--resume', pre_load=False)  # the last cases only, not all of them
    names = cr.list_cases('driver', recurse=False, out_stream=None)
    for name in reversed(names):
        case = cr.get_case(name)
        if case.success:
            return name, case.get_design_vars(scaled=False)
    raise InputError(
        f'--resume: recorder file {str(path)!r} holds no successful driver case to resume from'
    )


def resume_start(out, case, kind):
    """
    Where a resumed run starts: the last good design of ``out/cases.sql``, once it is this case's.

    Parameters
    ----------
    out : Path
        The run directory.
    case : Case
        The case the recorder must hold.
    kind : str
        The kind of run it must have been stamped as (``study``, ``sweep``).

    Returns
    -------
    tuple
        What `last_recorded_design` returns.

    Raises
    ------
    InputError
        If there is no recorder, or it is of another case or kind of run, or holds no
        successful driver case.
    """
    from scmdao.core.recording import check_recorder  # (OpenMDAO: not for the lock alone)

    rec = out / 'cases.sql'
    if not rec.is_file():
        raise InputError(f'--resume: no recorder file {str(rec)!r} to resume from')
    check_recorder(rec, '--resume', kind=(kind,), case=case)
    return last_recorded_design(rec)


def set_start(prob, rec, design):
    """
    Start a resumed run from a recorded design that has this problem's design variables.

    Parameters
    ----------
    prob : om.Problem
        The set-up problem.
    rec : Path
        The recorder file the design comes from (for messages).
    design : dict
        The recorded design variables (`last_recorded_design`).

    Raises
    ------
    InputError
        If the design variables are those of another problem, or a value is not finite.
    """
    want = set(prob.model.get_design_vars(get_sizes=False))
    if set(design) != want:
        extra, lost = sorted(set(design) - want), want - set(design)
        raise InputError(
            f'--resume: recorder file {str(rec)!r} records the design variables of another '
            f'problem ({", ".join(extra[:4]) or "none"} not of this case, {len(lost)} of its '
            f'{len(want)} missing); allowed: a recorder of this case'
        )
    for key, val in design.items():
        val = np.asarray(val, dtype=float)
        try:
            if not np.isfinite(val).all():
                raise ValueError('not finite')
            prob.set_val(key, val)
        except ValueError as err:
            raise InputError(
                f'--resume: recorder file {str(rec)!r} records {key} = '
                f'{val.ravel()[:6].tolist()} ({err}); allowed: the finite values of a recorder '
                f'of this case'
            ) from None
