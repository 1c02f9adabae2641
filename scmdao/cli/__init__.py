"""
The ``scmdao`` command line: ``scmdao [--debug] COMMAND ...``.

The commands (``scmdao COMMAND --help`` for the options of each):

- ``info``: the nominal vehicle: mass properties, cavity, level trim, loads and range.
- ``trim``: the lowest-thrust trim of a case's start design (level, or a level turn).
- ``run``: a study of a case: driver, recorder, summary, report and N2 (a case with a
  ``[sweep]``: one study per T_max).
- ``map``: a design-space map over two design variables (in parallel under mpiexec).
- ``maneuver``: the minimum-time heading change of a case's start design.
- ``plot``: the plots of a recorder file, a study's or a map's.
- ``front``: the optimal range against T_max, the epsilon-constraint sweep.
- ``n2``: the N2 diagrams and XDSMs of cases.
- ``xdsm``: the XDSMs of cases.

Each command is a module of this package with one (``setup_parser``, ``execute``) pair, as
OpenMDAO's ``openmdao`` command keeps them (`openmdao.utils.om`); `COMMANDS` lists them in the
order of ``scmdao --help``. A module imports at its top what is light (the case files, the
argument types); the solvers and what loads OpenMDAO or matplotlib are imported by its executor,
so that the parser alone (``scmdao --help``, a bad option) answers at once.

Exit status: 0 ok, 1 optimization failed or infeasible, 2 bad input (one line on stderr,
``scmdao: <what is wrong>``), 4 disk full, 130/143 interrupted (SIGINT/SIGTERM).
"""

import argparse
import os
import sqlite3
import sys

from scmdao.cli import design_map, front, info, maneuver, n2, plot, run, trim, xdsm
from scmdao.core.errors import InputError
from scmdao.core.interrupt import RunInterrupted
from scmdao.core.output import DiskFull, is_disk_full

#: The commands, in the order of ``scmdao --help``: name: (setup_parser, executor, help).
COMMANDS = {
    name: (module.setup_parser, module.execute, module.HELP)
    for name, module in (
        ('info', info),
        ('trim', trim),
        ('run', run),
        ('map', design_map),
        ('maneuver', maneuver),
        ('plot', plot),
        ('front', front),
        ('n2', n2),
        ('xdsm', xdsm),
    )
}

_DEBUG_HELP = 'show the traceback of an error (for bug reports)'


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``scmdao: <what is wrong>``, exit code 2."""

    def error(self, message):
        """Print the error as one line and exit with status 2."""
        print(f'{self.prog}: {message}', file=sys.stderr)
        raise SystemExit(2)


def build_parser():
    """
    The parser of the ``scmdao`` command, with a subparser per entry of `COMMANDS`.

    Returns
    -------
    argparse.ArgumentParser
        The parser; a parsed command's executor is its ``executor``.
    """
    # --debug before or after the subcommand: the subcommand's copy has no default, so that it
    # does not reset the value that ``scmdao --debug run ...`` set
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument('--debug', action='store_true', default=argparse.SUPPRESS, help=_DEBUG_HELP)
    parser = _Parser(
        prog='scmdao',
        description='Configuration optimization of a supercavitating vehicle with OpenMDAO.',
        epilog='exit status: 0 ok, 1 optimization failed or infeasible, 2 bad input, '
        '4 disk full, 130/143 interrupted (SIGINT/SIGTERM)',
    )
    parser.add_argument('--debug', action='store_true', help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    for name, (setup_parser, executor, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, parents=[common])
        setup_parser(p)
        p.set_defaults(executor=executor)
    return parser


def _fail(err):
    """Print an input error as one line and return exit status 2."""
    text = ' '.join(str(err).split())
    print(f'scmdao: {text}', file=sys.stderr)
    return 2


def main(argv=None):
    """
    Entry point of the ``scmdao`` command.

    Parameters
    ----------
    argv : list of str or None
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.
    """
    os.environ.setdefault('OPENMDAO_REPORTS', '0')
    args = build_parser().parse_args(argv)
    try:
        return args.executor(args)
    except InputError as err:
        if args.debug:
            raise
        return _fail(err)
    except (DiskFull, OSError, sqlite3.OperationalError) as err:
        if args.debug or not (isinstance(err, OSError) or is_disk_full(err)):
            raise
        where = f' {err.filename!r}' if getattr(err, 'filename', None) else ''
        if is_disk_full(err):  # one line, status 4: what was kept and how to go on
            text = err if isinstance(err, DiskFull) else f'disk full: cannot write{where}: '
            text = text if isinstance(err, DiskFull) else text + (err.strerror or str(err))
            print(f'scmdao: {" ".join(str(text).split())}', file=sys.stderr)
            return DiskFull.exit_code
        where = f': {err.filename!r}' if err.filename else ''  # an output path after all
        return _fail(f'cannot write{where}: {err.strerror or err}')
    except RunInterrupted as err:
        out = getattr(err, 'out_dir', None)
        more = getattr(err, 'detail', None) or (
            f'; every recorded case is kept in {out}, its summary.json says interrupted'
            if out is not None
            else ''
        )
        print(f'scmdao: {err}{more}', file=sys.stderr)
        if args.debug:
            raise
        return err.exit_code
