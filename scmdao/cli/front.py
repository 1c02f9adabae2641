"""``scmdao front``: the optimal range against T_max, the epsilon-constraint sweep."""

from scmdao.cli.options import add_progress_flags, add_yes, display, int_at_least, positive
from scmdao.core.errors import InputError, writable_dir
from scmdao.core.paths import default_out
from scmdao.problem.case import load_case
from scmdao.problem.front import (
    BRACKET_WIDTH,
    KNEE_WIDTH,
    RANGE_TOL,
    REFINE,
    parse_tmax,
    run_front,
)
from scmdao.problem.front_report import front_markdown

HELP = 'range against T_max: the epsilon-constraint sweep, continued both ways'


def setup_parser(parser):
    """
    Set up the parser of ``scmdao front`` (with the front's refinement options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    add_yes(parser)
    parser.add_argument('case', help='case file (TOML) with a maneuver constraint')
    parser.add_argument(
        '--tmax', required=True, help='LO:HI:K, K limits from LO to HI seconds (e.g. 3:8:11)'
    )
    parser.add_argument('--out', default=None, help='output directory (default out/<case>_front)')
    add_progress_flags(parser)
    parser.add_argument(
        '--no-fallback',
        action='store_true',
        help='do not run the GlobalSearch driver at the edge of the infeasible bracket',
    )
    parser.add_argument(
        '--refine',
        type=int_at_least('--refine', 0),
        default=REFINE,
        help='at most N limits added by bisection at the knee and the infeasible bracket '
        f'(default {REFINE}; 0: the listed limits only)',
    )
    parser.add_argument(
        '--range-tol',
        type=positive('--range-tol'),
        default=RANGE_TOL,
        help='bisect neighbours whose optimal ranges differ by more than this (m, default '
        f'{RANGE_TOL:g})',
    )
    parser.add_argument(
        '--knee-width',
        type=positive('--knee-width'),
        default=KNEE_WIDTH,
        help=f'... while more than this apart (s, default {KNEE_WIDTH:g})',
    )
    parser.add_argument(
        '--bracket-width',
        type=positive('--bracket-width'),
        default=BRACKET_WIDTH,
        help=f'bisect the infeasible bracket while wider than this (s, default {BRACKET_WIDTH:g})',
    )


def execute(args):
    """
    Run the front and print its table.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status: 0 if some limit was met, 1 otherwise.
    """
    values = parse_tmax(args.tmax)  # checked before the case and the model load
    case = load_case(args.case)
    if case.maneuver is None:
        raise InputError(
            f'{args.case}: case {case.name!r} has no maneuver constraint; allowed: a case with '
            '[constraints] maneuver = {...}'
        )
    out = args.out or default_out(case.name, '_front')
    writable_dir('--out', out)
    with display(args) as shown:
        rows = run_front(
            case,
            out,
            values,
            args.quiet,
            fallback=not args.no_fallback,
            allow_large=args.yes,
            progress=shown,
            refine=args.refine,
            range_tol=args.range_tol,
            knee_width=args.knee_width,
            bracket_width=args.bracket_width,
        )
    print(front_markdown(case.name, rows))
    print(f'wrote {out}/front.json, {out}/front.md, {out}/front.png and one directory per run')
    return 0 if any(r['success'] for r in rows) else 1
