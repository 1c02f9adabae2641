"""
What the commands share: the argument types, the flags of the runs, their progress display.

An argument type raises ``argparse.ArgumentTypeError`` with the whole message (``--speed '-1'
must be a number > 0``); the parser prints it as one line and exits with status 2.
"""

import argparse
from contextlib import nullcontext

from scmdao.core.errors import InputError, number
from scmdao.core.progress import Display

#: The help of ``--reports``.
REPORTS_HELP = (
    "write OpenMDAO's reports (N2, scaling, optimizer, total coloring, inputs) into "
    'DIR/<problem>_out/reports'
)


def float_arg(option, text):
    """
    A finite number given to an option.

    Parameters
    ----------
    option : str
        The option, for messages.
    text : str
        What was given.

    Returns
    -------
    float
        The number.

    Raises
    ------
    argparse.ArgumentTypeError
        If it is not a finite number.
    """
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number') from None
    try:
        return number(option, v)
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def positive(option):
    """The type of an option that takes a number > 0."""

    def parse(text):
        v = float_arg(option, text)
        if v <= 0.0:
            raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number > 0')
        return v

    return parse


def at_least(option, minimum):
    """The type of an option that takes a number >= ``minimum``."""

    def parse(text):
        v = float_arg(option, text)
        if v < minimum:
            raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number >= {minimum:g}')
        return v

    return parse


def int_at_least(option, minimum):
    """The type of an option that takes an integer >= ``minimum``."""

    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f'{option} {text!r} must be an integer >= {minimum}'
            ) from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f'{option} {text!r} must be an integer >= {minimum}')
        return v

    return parse


def grid(text):
    """The type of ``--grid``: ``NxM``, two integers >= 2."""
    try:
        nx, ny = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'--grid {text!r} must be NxM with integers >= 2, e.g. 21x21'
        ) from None
    if nx < 2 or ny < 2:
        raise argparse.ArgumentTypeError(f'--grid {text!r} must be NxM with integers >= 2')
    return nx, ny


def _float_list(option, text, example):
    parts = text.split(',')
    if not text.strip() or any(not p.strip() for p in parts):
        raise argparse.ArgumentTypeError(
            f'{option} {text!r} must be comma-separated numbers, e.g. {example}'
        )
    return [float_arg(option, p) for p in parts]


def times(text):
    """The type of ``--tmax`` of a map: comma-separated times > 0 s."""
    vals = _float_list('--tmax', text, '5.5,4.5')
    if any(v <= 0.0 for v in vals):
        raise argparse.ArgumentTypeError(f'--tmax {text!r}: every time must be > 0 s')
    return vals


def value_range(option):
    """The type of an option that takes ``LOWER,UPPER`` with LOWER < UPPER."""

    def parse(text):
        vals = _float_list(option, text, '0.03,0.09')
        if len(vals) != 2 or not vals[0] < vals[1]:
            raise argparse.ArgumentTypeError(
                f'{option} {text!r} must be LOWER,UPPER with LOWER < UPPER'
            )
        return tuple(vals)

    return parse


def add_yes(parser):
    """``--yes`` of a command that starts a long run (a run above a soft limit of its size)."""
    parser.add_argument(
        '--yes',
        action='store_true',
        help='start a run above a soft limit of its size (grid, intervals, sweep, front, '
        'samples; docs/studies.md, "Limits"), after its estimate of time and memory',
    )


def add_progress_flags(parser):
    """``--quiet`` and ``--verbose`` of a command that runs studies."""
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument(
        '--quiet', action='store_true', help='no progress lines (DIR/run.log has them all)'
    )
    shown.add_argument(
        '--verbose',
        action='store_true',
        help='print every driver iteration (a live status line per stage otherwise; '
        'DIR/run.log has every iteration either way)',
    )


def display(args):
    """
    The progress display of a command: live in a terminal.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments (``quiet``, and ``verbose`` if it has it).

    Returns
    -------
    context manager
        Yields the `scmdao.core.progress.Display`, or None with ``--quiet``.
    """
    if args.quiet:
        return nullcontext()
    return Display(verbose=getattr(args, 'verbose', False))
