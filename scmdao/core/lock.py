"""
One run per output directory: the lock file ``DIR/.scmdao.lock``.

A run takes the lock before it touches anything in its directory (``os.open`` with
``O_CREAT | O_EXCL``: of two runs that start at once, one creates the file and the other finds
it). The file holds the owner's pid, host, start time and command, so that a second run is refused
with a message naming the first. A lock left by a run that died (SIGKILL, a crash) names a pid
that no longer exists on this host: the next run takes it over and says so.
"""

import contextlib
import json
import os
import socket
import sys
import time
from pathlib import Path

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
