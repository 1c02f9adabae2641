"""``scmdao xdsm``: the XDSM of cases' problems (``<case>_xdsm.html``)."""

from scmdao.core.errors import writable_dir
from scmdao.problem.case import load_case

HELP = "write the XDSM of cases' problems (<case>_xdsm.html, default n2_diagrams/)"


def setup_parser(parser):
    """
    Set up the parser of ``scmdao xdsm``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument('cases', nargs='+', help='case files (TOML)')
    parser.add_argument('--out', default='n2_diagrams', help='output directory')


def execute(args):
    """
    Write each case's XDSM and print its path.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status.
    """
    from scmdao.problem.builder import build_problem
    from scmdao.problem.xdsm import write_xdsm

    cases = [load_case(path) for path in args.cases]  # every case checked before any is built
    writable_dir('--out', args.out)
    for case in cases:
        print(f'wrote {write_xdsm(build_problem(case), args.out, case.name)}')
    return 0
