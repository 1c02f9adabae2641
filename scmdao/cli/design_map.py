"""``scmdao map``: a design-space map over two design variables (in parallel under mpiexec)."""

from pathlib import Path

from scmdao.cli.options import (
    REPORTS_HELP,
    add_yes,
    display,
    grid,
    int_at_least,
    times,
    value_range,
)
from scmdao.problem.case import load_case

HELP = (
    'design-space map over two design variables: range, T_mocp, feasible regions '
    '(in parallel under mpiexec)'
)


def setup_parser(parser):
    """
    Set up the parser of ``scmdao map``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    add_yes(parser)
    parser.add_argument('case', help='case file (TOML)')
    parser.add_argument('--grid', type=grid, default=(21, 21), help='NxM grid (default 21x21)')
    parser.add_argument('--x', default='cavitator_diameter', help='first map variable (d_c)')
    parser.add_argument('--y', default='speed', help='second map variable (V)')
    parser.add_argument(
        '--tmax',
        type=times,
        default=None,
        help="T_max limits (s), comma-separated; default the case's",
    )
    parser.add_argument(
        '--x-range',
        type=value_range('--x-range'),
        default=None,
        help="LOWER,UPPER of x (default the case's bounds)",
    )
    parser.add_argument(
        '--y-range',
        type=value_range('--y-range'),
        default=None,
        help="LOWER,UPPER of y (default the case's bounds)",
    )
    parser.add_argument('--out', default=None, help='output directory (default out/<case>_map)')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    parser.add_argument(
        '--procs-per-model',
        type=int_at_least('--procs-per-model', 1),
        default=1,
        help='MPI ranks per model copy (the points are spread over size / this copies)',
    )
    parser.add_argument(
        '--resume',
        action='store_true',
        help='continue an interrupted map: keep DIR/cases.sql (as DIR/cases.part<k>.sql) and '
        'evaluate only the grid points it misses (same --grid, --x, --y, ranges and --tmax)',
    )
    parser.add_argument('--reports', action='store_true', help=REPORTS_HELP)


def execute(args):
    """
    Run the map and print its counts, its best point and the files written.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status.
    """
    from scmdao.maps.run import run_map

    case = load_case(args.case)
    nx, ny = args.grid
    ranges = {k: getattr(args, k) for k in ('x_range', 'y_range') if getattr(args, k) is not None}
    with display(args) as shown:
        s = run_map(
            case,
            grid=(nx, ny),
            x_name=args.x,
            y_name=args.y,
            max_times=args.tmax,
            out_dir=args.out,
            quiet=args.quiet,
            procs_per_model=args.procs_per_model,
            resume=args.resume,
            reports=args.reports,
            allow_large=args.yes,
            progress=shown,
            **ranges,
        )
    if s is None:  # an MPI rank other than 0
        return 0
    feas = ', '.join(f'{n} for T_max = {t} s' for t, n in s['n_feasible'].items())
    u = s['best']['unconstrained']
    print(
        f'{case.name}: {s["n_points"]} points in {s["wall_s"]:.1f} s on {s["n_ranks"]} rank(s); '
        f'{s["n_failed"]} failed, {s["n_config_feasible"]} configurationally feasible; '
        f'feasible: {feas}'
    )
    if u:
        print(
            f'best point without the maneuver limit: D = {u["range"]:.1f} m at '
            f'{s["x_name"]} = {u[s["x_name"]]:g}, {s["y_name"]} = {u[s["y_name"]]:g} '
            f'(T_mocp = {u["maneuver_time"]:.3f} s)'
        )
    out = Path(s['out_dir'])
    print(
        f'wrote {out}/map.json, {", ".join(Path(p).name for p in s["plots"])}, '
        f'{", ".join(s["recorder_files"])}'
    )
    return 0
