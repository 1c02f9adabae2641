"""
Names that are names, and output paths that stay inside their output folder.

A case's name becomes a folder and file names (``out/<name>``, ``<name>.html``, the folders of a
sweep's points), so it must be one safe path component: `check_name` refuses ``..``, ``.``, a
slash, a NUL byte, an empty or overlong name, a leading dash or dot (an option or a hidden file)
and anything beyond ASCII letters, digits and ``_ . + -``. Every path that scmdao writes below an
output folder is made with `inside`, which resolves it (following symbolic links) and refuses
one that lands outside the folder, before anything is written.
"""

import os
import re
from pathlib import Path

from scmdao.core.errors import InputError, InputTypeError, shown

#: The longest name of a case file (characters): its output folders add suffixes to it
#: (``_maneuver``, ``_tmax_<T>_tightening``), and every file system takes 255 bytes per name.
MAX_NAME_LENGTH = 64
#: The longest name `check_name` takes from a derived case (a sweep's or a front's point).
MAX_DERIVED_NAME_LENGTH = 128
_NAME = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_.+-]*')


def name_rule(max_length=MAX_NAME_LENGTH):
    """What a name may be, in words (the end of every refusal's message)."""
    return (
        f'allowed: one path component of 1 to {max_length} ASCII letters, digits and "_.+-", '
        'starting with a letter, a digit or "_" (no "/", no "..")'
    )


def check_name(key, value, max_length=MAX_NAME_LENGTH, error=InputError, type_error=None):
    """
    A name that is one safe path component, else `InputError` naming it and the rule.

    Parameters
    ----------
    key : str
        The input's name, for the message (``name``).
    value : object
        The value.
    max_length : int
        The longest name allowed.
    error : type
        The `InputError` subclass of a bad name.
    type_error : type or None
        The exception of a value that is not a string (default `InputTypeError`).

    Returns
    -------
    str
        The name.
    """
    if not isinstance(value, str):
        raise (type_error or InputTypeError)(
            f'{key} = {shown(value)} must be a string; {name_rule(max_length)}'
        )
    if not value or len(value) > max_length or not _NAME.fullmatch(value):
        raise error(f'{key} = {shown(value)} is not a safe name; {name_rule(max_length)}')
    return value


def _resolved(option, path):
    try:
        return Path(os.path.realpath(path))
    except (OSError, ValueError) as err:  # a loop of symbolic links, a NUL byte
        raise InputError(f'{option} {shown(str(path))} cannot be resolved: {err}') from None


def inside(folder, *parts, option='--out'):
    """
    A path below an output folder, checked to resolve to a place inside it.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    *parts : str
        The path below it (file or folder names; made by scmdao from checked names).
    option : str
        The option that named the folder, for the message.

    Returns
    -------
    Path
        ``folder / parts`` (not resolved: the messages show the path as it was given).

    Raises
    ------
    InputError
        If the path resolves outside the folder: a part that is ``..`` or absolute, or a
        symbolic link on the way that points out of it.
    """
    base = Path(folder)
    path = base.joinpath(*parts)
    root, real = _resolved(option, base), _resolved(option, path)
    if not real.is_relative_to(root):
        raise InputError(
            f'{option}: the output path {shown(str(path))} resolves to {shown(str(real))}, '
            f'outside the output folder {shown(str(base))}; allowed: paths inside it (no "..", '
            'no symbolic link out of it)'
        )
    return path


def check_outputs(folder, names, option='--out'):
    """
    Check, before anything is written or cleared, that each output file resolves inside the folder.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    names : sequence of str
        The files a run writes there.
    option : str
        The option that named the folder.

    Returns
    -------
    Path
        The folder.
    """
    for name in names:
        inside(folder, name, option=option)
    return Path(folder)


def default_out(name, suffix=''):
    """The default output folder of a case, ``out/<name><suffix>``, checked to lie in ``out``."""
    check_name('name', name, max_length=MAX_DERIVED_NAME_LENGTH)
    return inside('out', f'{name}{suffix}')
