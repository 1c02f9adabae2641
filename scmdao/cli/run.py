"""``scmdao run``: a study (its driver, recorder, summary, report and N2), or a case's sweep."""

from pathlib import Path

from scmdao.cli.options import REPORTS_HELP, add_progress_flags, add_yes, display
from scmdao.core.errors import InputError, writable_dir
from scmdao.core.paths import default_out
from scmdao.problem.case import load_case
from scmdao.problem.report import performance_lines

HELP = 'run a study: driver, recorder, summary, report, N2'


def setup_parser(parser):
    """
    Set up the parser of ``scmdao run``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    add_yes(parser)
    parser.add_argument('case', help='case file (TOML)')
    parser.add_argument('--out', default=None, help='output directory (default out/<case>)')
    add_progress_flags(parser)
    parser.add_argument(
        '--n2-dir',
        default=None,
        help='directory of the N2 diagram (default DIR/n2_diagrams, inside the output directory)',
    )
    parser.add_argument(
        '--resume',
        action='store_true',
        help='continue an interrupted run from the last design recorded in '
        'DIR/cases.sql (kept as DIR/cases.part<k>.sql)',
    )
    parser.add_argument('--reports', action='store_true', help=REPORTS_HELP)


def execute(args):
    """
    Run the case's study (or its sweep) and print its performance table (or the sweep's).

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status: 0 on success (a sweep: some T_max met), 1 otherwise.
    """
    case = load_case(args.case)
    out = args.out or default_out(case.name)
    writable_dir('--out', out)  # checked before the model is imported (run_study checks again)
    if args.n2_dir is None:  # nothing is written outside the output directory unless asked
        args.n2_dir = str(Path(out) / 'n2_diagrams')
    writable_dir('--n2-dir', args.n2_dir)
    if case.sweep is not None:
        return _sweep(case, out, args)
    from scmdao.problem.runner import run_study

    with display(args) as shown:
        s = run_study(
            case,
            out,
            quiet=args.quiet,
            n2_dir=args.n2_dir,
            resume=args.resume,
            reports=args.reports,
            allow_large=args.yes,
            progress=shown,
        )
    if s is None:  # an MPI rank other than 0: rank 0 reports
        return 0
    print('\n'.join(performance_lines(s)))
    if 'error' in s:
        print(
            f'\nthe run stopped on a failed analysis (SLSQP cannot go on after one): '
            f'{s["error"][:600]}'
        )
    print(
        f'\n{case.name}: {"success" if s["success"] else "FAILED"}; wrote {out}/summary.json, '
        f'{out}/report.md, {out}/cases.sql'
    )
    return 0 if s['success'] else 1


def _sweep(case, out, args):
    """Run a case's sweep and print its table; exit status 0 if some T_max was met."""
    if args.resume:
        raise InputError(
            f'--resume: case {case.name!r} is a sweep; allowed: --resume of a single '
            f'study (resume one point with scmdao run on a case of that T_max)'
        )
    from scmdao.core.parallel import world_comm
    from scmdao.problem.sweep import run_sweep, sweep_markdown

    with display(args) as shown:
        rows = run_sweep(
            case,
            out,
            args.quiet,
            args.n2_dir,
            reports=args.reports,
            allow_large=args.yes,
            progress=shown,
        )
    met = any(r['success'] for r in rows)
    world = world_comm()
    if world is not None and world.rank != 0:
        return 0 if met else 1
    print(sweep_markdown(case.name, rows))
    print(f'wrote {out}/sweep.json, {out}/sweep.md and one directory per T_max')
    return 0 if met else 1
