"""
The files a run writes: each whole or not at all, and a full disk said in one line.

A summary is written to a temporary file beside it and renamed over it (`write_text_atomic`), so
that a full disk, a signal or a kill leaves the old file or the new one, never half of one. A
full disk (``OSError`` ENOSPC or EDQUOT, sqlite's ``database or disk is full``) anywhere in a run
becomes `DiskFull`, whose message says what was kept; the command line prints it as one line and
exits with `DiskFull.exit_code` (4).
"""

import contextlib
import errno
import os
import sqlite3
import tempfile
from pathlib import Path


class DiskFull(Exception):  # noqa: N818 (a condition, as the OSError it stands for)
    """
    A run stopped because its disk is full; the message says what it kept and how to go on.

    Parameters
    ----------
    message : str
        One line.
    out_dir : Path or None
        The run's directory.
    """

    #: The exit status of the command line.
    exit_code = 4

    def __init__(self, message, out_dir=None):
        super().__init__(message)
        self.out_dir = out_dir


def is_disk_full(err):
    """
    True if an exception says that the disk (or the user's quota) is full.

    Parameters
    ----------
    err : BaseException
        The exception.

    Returns
    -------
    bool
        For `DiskFull`, ``OSError`` with errno ENOSPC or EDQUOT, and sqlite's SQLITE_FULL.
    """
    if isinstance(err, DiskFull):
        return True
    if isinstance(err, OSError):
        return err.errno in (errno.ENOSPC, errno.EDQUOT)
    if isinstance(err, sqlite3.OperationalError):
        code = getattr(err, 'sqlite_errorcode', None)
        return code == sqlite3.SQLITE_FULL or 'database or disk is full' in str(err)
    return False


def reason(err):
    """The words of a disk-full exception, for a message (``No space left on device``)."""
    if isinstance(err, OSError) and err.strerror:
        return err.strerror
    return ' '.join(str(err).split())


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path, text):
    """
    Write a text file whole or not at all: into a temporary file beside it, then renamed over it.

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content.

    Raises
    ------
    OSError
        If it cannot be written (the temporary file is removed, the old file is kept).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix='.tmp')
    try:
        # UTF-8 whatever the locale (an XDSM page embeds non-ASCII script), and the mode a
        # plain open() would give (mkstemp's is 0600)
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def try_write_text(path, text):
    """
    `write_text_atomic`, or nothing if the disk is full.

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content.

    Returns
    -------
    bool
        Whether the file was written.
    """
    try:
        write_text_atomic(path, text)
    except OSError as err:
        if not is_disk_full(err):
            raise
        return False
    return True


class LineLog:
    """
    A log a run writes line by line (``run.log``): each line reaches the file as it is written.

    Every line is flushed to the operating system when written, so that a run stopped by a
    signal, an error or SIGKILL leaves every line it wrote (the file is whole up to its last
    line); `close` also syncs it to the disk. A full disk raises ``OSError`` from `write`
    (`is_disk_full`), as it does from the recorder.

    Parameters
    ----------
    path : str or Path
        The file (created; its directory must exist).
    append : bool
        Append to an existing file (a resumed run) instead of starting it anew.
    """

    def __init__(self, path, append=False):
        self.path = Path(path)
        self._file = open(self.path, 'a' if append else 'w', encoding='utf-8')  # noqa: SIM115

    def write(self, line):
        """
        Write one line (without its newline) and flush it.

        Parameters
        ----------
        line : str
            The line.
        """
        self._file.write(line + '\n')
        self._file.flush()

    def close(self):
        """Sync the file to the disk and close it (a second call does nothing)."""
        if self._file.closed:
            return
        try:
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()


#: The file beside a finished result that says which of its plots were not written, and why.
PLOTS_NOTE = 'plots.json'


def write_final(out, files, plots, plot_names, remake, done):
    """
    Write a finished run's result, then its plots: once the result is written it is final.

    The result files are written whole (`write_text_atomic`), with signals held off until the
    last one is written (`scmdao.core.interrupt.deferred`). After that a signal, a full disk or a
    plotting error may stop the plots, but nothing rewrites the result: `PLOTS_NOTE` beside it
    says which plots are missing, why, and the command that makes them.

    Parameters
    ----------
    out : Path
        The run's directory.
    files : list of (Path, str)
        The result: each file and its text, the first the summary (``summary.json``).
    plots : callable
        Writes the plots and returns their paths.
    plot_names : list of str
        The file names of the plots, for `PLOTS_NOTE`.
    remake : str
        The command that makes the plots from the recorder.
    done : list
        Gets the summary's path appended once the result is written: from then on the caller
        must not write another summary, whatever is raised.

    Returns
    -------
    list of Path
        The plots written (empty after a plotting error, which is printed as a warning).

    Raises
    ------
    DiskFull
        If the disk is full; its message says which files were written.
    RunInterrupted
        After a signal; once the result is written, with ``final = True`` and ``detail`` (the
        rest of its message).
    """
    from scmdao.core.interrupt import RunInterrupted, deferred

    written = []
    try:
        with deferred():
            for path, text in files:
                try:
                    write_text_atomic(path, text)
                except OSError as err:
                    if not is_disk_full(err):
                        raise
                    kept = f'{", ".join(written)} written (final), ' if written else ''
                    raise DiskFull(
                        f'disk full ({reason(err)}) in {out}: {kept}{path.name} not written', out
                    ) from None
                written.append(path.name)
            done.append(files[0][0])
        return _plots(out, plots, plot_names, remake, files[0][0])
    except RunInterrupted as err:
        if done and not getattr(err, 'final', False):
            _note(out, 'interrupted', str(err), plot_names, remake)
            err.final, err.out_dir = True, out
            err.detail = (
                f'; the result in {files[0][0]} is complete and final, its plots are not all '
                f'written ({out / PLOTS_NOTE}): {remake}'
            )
        raise


def _plots(out, plots, plot_names, remake, summary):
    """The plots of a finished result: a full disk raises `DiskFull`, another error warns."""
    try:
        return plots()
    except Exception as err:
        if is_disk_full(err):
            _note(out, 'disk_full', f'disk full: {reason(err)}', plot_names, remake)
            raise DiskFull(
                f'disk full ({reason(err)}) while writing the plots in {out}; the result in '
                f'{summary} is complete and final; the plots: {remake}',
                out,
            ) from None
        _note(out, 'failed', f'{type(err).__name__}: {err}', plot_names, remake)
        import sys

        print(f'scmdao: warning: could not write the plots in {out}: {err!r}', file=sys.stderr)
        return []


def _note(out, status, why, plot_names, remake):
    """Write `PLOTS_NOTE` (if the disk lets it), holding off signals while it is written."""
    import json

    from scmdao.core.interrupt import deferred

    missing = [n for n in plot_names if not (out / n).is_file()]
    text = json.dumps({'status': status, 'reason': why, 'missing': missing, 'remake': remake})
    with deferred():
        try_write_text(out / PLOTS_NOTE, text + '\n')


def save_figure(fig, path, **kwargs):
    """
    ``fig.savefig(path)``, whole or not at all (into a temporary file, then renamed).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The file; its suffix gives the format.
    **kwargs
        More keywords of ``savefig`` (``dpi``).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix=path.suffix)
    os.close(fd)
    try:
        fig.savefig(tmp, **kwargs)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
