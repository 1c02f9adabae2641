"""``scmdao trim``: the lowest-thrust trim of a case's start design (level, or a level turn)."""

import json
from pathlib import Path

from scmdao.cli.options import at_least, positive
from scmdao.core.errors import writable_file
from scmdao.problem.case import load_case

HELP = "lowest-thrust trim of a case's start design"


def setup_parser(parser):
    """
    Set up the parser of ``scmdao trim``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument('case', help='case file (TOML)')
    parser.add_argument(
        '--speed', type=positive('--speed'), default=None, help="speed (m/s); default the case's"
    )
    parser.add_argument(
        '--load-factor',
        type=at_least('--load-factor', 1.0),
        default=1.0,
        help='load factor of a level turn (>= 1)',
    )
    parser.add_argument('--json', default=None, help='also write the trim to this JSON file')


def execute(args):
    """
    Solve and print the trim (and write it to ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status: 0, or 2 if no trim was found.
    """
    from scmdao.trim.solve import trim

    case = load_case(args.case)
    if args.json:
        writable_file('--json', args.json)
    r = trim(
        case.design,
        speed=args.speed,
        load_factor=args.load_factor,
        env=case.environment,
        raise_on_failure=False,
    )
    print(r.summary())
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {
                    'success': r.success,
                    'status': r.status,
                    'speed': r.speed,
                    'load_factor': r.load_factor,
                    'turn_rate': r.turn_rate,
                    'unknowns': r.unknowns,
                    'residual_norm': r.residual_norm,
                    'constraints': r.constraints,
                },
                indent=2,
            )
        )
    return 0 if r.success else 2
