"""``scmdao plot``: the plots of a recorder file, a study's or a map's, from the file alone."""

from pathlib import Path

from scmdao.core.errors import InputError, writable_dir
from scmdao.geometry.design import DESIGN_VARIABLES

HELP = "plots of a recorder file: a study's history and configuration, or a map's"


def setup_parser(parser):
    """
    Set up the parser of ``scmdao plot``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument(
        'cases_sql',
        help="recorder file, e.g. a study's or a map's DIR/cases.sql (an MPI map's per-rank "
        'files DIR/cases.sql_<rank> are read together)',
    )
    parser.add_argument(
        '--out', default=None, help='output directory (default: that of the recorder file)'
    )


def execute(args):
    """
    Check the recorder file, make its plots and print their paths.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status.
    """
    from scmdao.core.recording import KINDS, check_recorder
    from scmdao.maps.plots import write_map_plots
    from scmdao.maps.reader import is_map_recording
    from scmdao.problem.plots import write_plots

    cases_sql = Path(args.cases_sql)
    info = check_recorder(cases_sql, 'plot', kind=KINDS)
    if args.out is not None:
        writable_dir('--out', args.out)
    kind = info.get('kind')
    if kind is None:  # recorded without identity: by an older scmdao, or by another program
        kind = 'map' if is_map_recording(cases_sql) else 'study'
    _check_contents(cases_sql, kind, is_map_recording)  # an identity can be forged
    paths = (
        write_map_plots(cases_sql, args.out) if kind == 'map' else write_plots(cases_sql, args.out)
    )
    for path in paths:
        print(path)
    return 0


def _check_contents(cases_sql, kind, is_map_recording):
    """Refuse a recorder whose cases are not those of scmdao's model of its kind."""
    from scmdao.core.recording import driver_cases  # (imported already by the executor)

    if (kind == 'map') != is_map_recording(cases_sql):
        raise InputError(
            f'plot {str(cases_sql)!r} says it holds a {kind} but its cases are not '
            f'{"the points of a map" if kind == "map" else "those of a study"}; allowed: a '
            f'recorder of scmdao run or scmdao map'
        )
    _, cases = driver_cases(cases_sql)
    first = cases[0]
    names = set(first.outputs or ()) | set(first.inputs or ())
    if 'range' not in names or not any(n in names for n in DESIGN_VARIABLES):
        raise InputError(
            f'plot {str(cases_sql)!r} holds the cases of another problem (no range nor design '
            f"variables of scmdao's model); allowed: a recorder of scmdao run or scmdao map"
        )
