"""``scmdao n2``: the N2 diagrams and XDSMs of cases' problems (or of a map point's model)."""

from scmdao.core.errors import writable_dir
from scmdao.problem.case import load_case

HELP = 'write the N2 diagrams and XDSMs of cases (default n2_diagrams/)'


def setup_parser(parser):
    """
    Set up the parser of ``scmdao n2``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument('cases', nargs='+', help='case files (TOML)')
    parser.add_argument('--out', default='n2_diagrams', help='output directory')
    parser.add_argument(
        '--map', action='store_true', help='the model of a map point instead (<case>_map.html)'
    )


def execute(args):
    """
    Write each case's N2 diagram and XDSM (``--map``: its map point's N2) and print their paths.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status.
    """
    from scmdao.maps.model import build_map_problem, map_grid
    from scmdao.problem.builder import build_problem
    from scmdao.problem.n2 import write_n2
    from scmdao.problem.xdsm import write_xdsm

    cases = [load_case(path) for path in args.cases]  # every case checked before any is built
    writable_dir('--out', args.out)
    for case in cases:
        if args.map:
            xs, ys = map_grid(case, 'cavitator_diameter', 'speed', 2, 2)
            prob = build_map_problem(case, 'cavitator_diameter', xs, 'speed', ys)
            prob.final_setup()
            # no XDSM: a map point's driver sets a grid, with no design variable, objective
            # or constraint to draw; the case's own XDSM is that of its study
            print(f'wrote {write_n2(prob, args.out, f"{case.name}_map")}')
        else:
            prob = build_problem(case)
            print(f'wrote {write_n2(prob, args.out, case.name)}')
            print(f'wrote {write_xdsm(prob, args.out, case.name)}')
    return 0
