"""
The exceptions of bad input, and the checks of numbers and paths that raise them.

Every check names the input, its value and what is allowed, in one line, so that the command
line can print the message as it is (``scmdao: <message>``, exit code 2) and the Python API can
raise it. `InputError` is a ``ValueError``; `InputTypeError` (a value of the wrong type) is also a
``TypeError``. Numbers may be Python or numpy scalars alike.
"""

import math
import numbers
import os
import reprlib
from pathlib import Path

import numpy as np


class InputError(ValueError):
    """A bad input: the message names it, its value and what is allowed."""


class InputTypeError(InputError, TypeError):
    """An input of the wrong type (a string where a number is needed, ...)."""


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 3, 80, 80
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6


def shown(value):
    """
    The value as a message shows it: its ``repr``, shortened (long strings, deep nesting).

    Parameters
    ----------
    value : object
        Any value (its ``repr`` may even raise).

    Returns
    -------
    str
        At most a few hundred characters.
    """
    try:
        return _REPR.repr(value)
    except Exception:  # a repr that fails
        return f'<{type(value).__name__}>'


def is_number(value):
    """True for Python and numpy real scalars, not for bools (``True`` is not a number here)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def number(key, value, positive=False, minimum=None, maximum=None, error=InputError):
    """
    A finite real number (Python or numpy scalar) as a float, else `InputError`.

    Parameters
    ----------
    key : str
        The input's name, for the message.
    value : object
        The value.
    positive : bool
        Require ``value > 0``.
    minimum, maximum : float or None
        Require ``minimum <= value <= maximum``.
    error : type
        The `InputError` subclass to raise for a bad value.

    Returns
    -------
    float
        The value.
    """
    if not is_number(value):
        raise InputTypeError(f'{key} = {shown(value)} must be a number')
    try:
        v = float(value)
    except (OverflowError, ValueError):
        raise error(f'{key} = {shown(value)} must be a finite number') from None
    if not math.isfinite(v):
        raise error(f'{key} = {v} must be finite')
    if positive and v <= 0.0:
        raise error(f'{key} = {v} must be > 0')
    if minimum is not None and v < minimum:
        raise error(f'{key} = {v} must be >= {minimum}')
    if maximum is not None and v > maximum:
        raise error(f'{key} = {v} must be <= {maximum}')
    return v


def integer(key, value, minimum=None, error=InputError):
    """
    An integer (Python or numpy; not a bool, not a float) as an int, else `InputError`.

    Parameters
    ----------
    key : str
        The input's name, for the message.
    value : object
        The value.
    minimum : int or None
        Require ``value >= minimum``.
    error : type
        The `InputError` subclass to raise for a bad value.

    Returns
    -------
    int
        The value.
    """
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)):
        more = f' >= {minimum}' if minimum is not None else ''
        raise InputTypeError(f'{key} = {shown(value)} must be an integer{more}')
    v = int(value)
    if minimum is not None and v < minimum:
        raise error(f'{key} = {v} must be an integer >= {minimum}')
    return v


def writable_dir(option, path):
    """
    Check that a directory can be created or written, without creating it.

    Parameters
    ----------
    option : str
        The option or argument that named it (``--out``), for the message.
    path : str or Path
        The directory.

    Returns
    -------
    Path
        The directory.

    Raises
    ------
    InputError
        If it is a file, lies below a file, or cannot be written.
    """
    p = Path(_path(option, path))
    if str(path) == '':
        raise InputError(f'{option} = {str(path)!r} must name a directory')
    if p.exists() and not p.is_dir():
        raise InputError(f'{option} {str(p)!r} is a file, not a directory')
    q = p
    while not q.exists():
        if q.parent == q:
            break
        q = q.parent
    if q.exists() and not q.is_dir():
        raise InputError(f'{option} {str(p)!r} lies below {str(q)!r}, which is a file')
    if not os.access(q, os.W_OK | os.X_OK) or _read_only_fs(q):
        raise InputError(f'{option} {str(p)!r} cannot be written ({str(q)!r} is read-only)')
    return p


def _path(option, path):
    """A path given as a string or path-like without a NUL byte, else `InputError`."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputTypeError(f'{option} = {shown(path)} must be a path (a string or a Path)')
    text = os.fspath(path)
    if not isinstance(text, str) or '\x00' in text:
        raise InputError(f'{option} = {shown(text)} is not a path; allowed: text without NUL bytes')
    return text


def _read_only_fs(path):
    """True if ``path`` is on a read-only file system (root's os.access says yes regardless)."""
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def writable_file(option, path):
    """
    Check that a file can be written: its directory exists and it is not a directory.

    Parameters
    ----------
    option : str
        The option that named it, for the message.
    path : str or Path
        The file.

    Returns
    -------
    Path
        The file.
    """
    p = Path(_path(option, path))
    if str(path) == '' or p.is_dir():
        raise InputError(f'{option} {str(p)!r} is a directory, not a file')
    parent = p.parent
    if not parent.exists():
        raise InputError(f'{option} {str(p)!r}: its directory {str(parent)!r} does not exist')
    if not parent.is_dir():
        raise InputError(f'{option} {str(p)!r} lies below {str(parent)!r}, which is a file')
    if not os.access(parent, os.W_OK | os.X_OK) or _read_only_fs(parent):
        raise InputError(f'{option} {str(p)!r} cannot be written ({str(parent)!r} is read-only)')
    if p.exists() and not os.access(p, os.W_OK):
        raise InputError(f'{option} {str(p)!r} cannot be written (it is read-only)')
    return p
