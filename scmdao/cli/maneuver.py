"""``scmdao maneuver``: the minimum-time heading change of a case's start design."""

import sys

from scmdao.cli.options import add_yes, int_at_least, positive
from scmdao.core.errors import writable_dir
from scmdao.core.interrupt import interruptible
from scmdao.core.paths import default_out, inside
from scmdao.core.rundir import locked
from scmdao.core.work import check
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.problem.case import load_case

HELP = "minimum-time heading change of a case's start design"


def setup_parser(parser):
    """
    Set up the parser of ``scmdao maneuver``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    add_yes(parser)
    parser.add_argument('case', help='case file (TOML)')
    parser.add_argument(
        '--heading',
        type=positive('--heading'),
        default=None,
        help='heading change (deg, > 0), default 40',
    )
    parser.add_argument(
        '--intervals',
        type=int_at_least('--intervals', 4),
        default=None,
        help=f'grid intervals (>= 4, default {DEFAULT_INTERVALS})',
    )
    parser.add_argument(
        '--out', default=None, help='output directory (default out/<case>_maneuver)'
    )


def execute(args):
    """
    Solve the maneuver, write ``maneuver.json`` and ``maneuver.png`` and print its result.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status: 0 if IPOPT converged, 1 otherwise.
    """
    from scmdao.maneuver.io import plot_maneuver, save_result
    from scmdao.maneuver.solve import maneuver
    from scmdao.maneuver.transcription import ManeuverError

    case = load_case(args.case)
    man = case.maneuver or {}
    heading = args.heading if args.heading is not None else man.get('heading_change_deg', 40.0)
    intervals = args.intervals
    if intervals is None:
        intervals = man.get('intervals', DEFAULT_INTERVALS)
    key = '--intervals' if args.intervals is not None else 'constraints.maneuver.intervals'
    check('intervals', intervals, key, allow_large=args.yes)
    out = writable_dir('--out', args.out or default_out(case.name, '_maneuver'))
    with locked(out), interruptible():
        try:
            r = maneuver(
                case.design,
                heading_change_deg=heading,
                intervals=intervals,
                env=case.environment,
                raise_on_failure=False,
            )
        except ManeuverError as err:  # no start could be solved at all (no level trim, time)
            print(f'scmdao: {case.name}: {" ".join(str(err).split())}', file=sys.stderr)
            return 1
        save_result(r, inside(out, 'maneuver.json'))
        plot_maneuver(
            r,
            inside(out, 'maneuver.png'),
            title=f'{case.name}: {heading:g} deg heading change, T = {r.time:.3f} s ({r.status})',
        )
        print(
            f'{case.name}: {heading:g} deg heading change at V = {case.design["speed"]} m/s in '
            f'T = {r.time:.4f} s; IPOPT {r.status}, {r.iterations} iterations, '
            f'{r.solve_time:.1f} s; trim residuals {r.trim_residual_norm[0]:.1e} (start), '
            f'{r.trim_residual_norm[1]:.1e} (end); worst path margin {r.min_margin() * 1000:.3f} mm'
        )
        print(f'wrote {out}/maneuver.json and {out}/maneuver.png')
        return 0 if r.success else 1
