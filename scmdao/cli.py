"""The ``scmdao`` command line: ``scmdao {info,trim,run,map} ...``."""

import argparse
import json
import os
import sqlite3
import sys
from pathlib import Path

import numpy as np

from scmdao.core.errors import InputError
from scmdao.core.interrupt import RunInterrupted
from scmdao.core.output import DiskFull, is_disk_full
from scmdao.core.paths import default_out, inside
from scmdao.core.work import check
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.problem import front as front_defaults


def _info(args):
    from scmdao.api import loads, mass_properties, nominal_design, trim, vehicle_from_design
    from scmdao.cavity import cavity as cav
    from scmdao.cavity.environment import Environment
    from scmdao.config import BREGUET_A0
    from scmdao.trim.residuals import trim_control, trim_state

    env = Environment()
    d = nominal_design()
    mp = mass_properties(d)
    sigma = cav.cavitation_number(d['speed'], env)
    print('Nominal vehicle (SPEC Table I)')
    print(
        f'  mass {mp.mass:.3f} kg, mass centre {mp.x_cm:.4f} m aft of the nose '
        f'(reference 2.31 m), density {mp.density:.2f} kg/m^3'
    )
    print(
        f'  inertia about the nose: axial {mp.inertia_axial:.4f}, transverse '
        f'{mp.inertia_transverse:.2f} kg m^2; about the mass centre '
        f'{mp.inertia_cm[1, 1]:.2f} kg m^2'
    )
    print(f'Cavity at V = {d["speed"]} m/s, depth {env.depth} m, p_c = {env.cavity_pressure} Pa')
    print(
        f'  sigma {sigma:.5f}, C_d {cav.drag_coefficient(sigma):.5f}, r_max '
        f'{cav.max_radius(d["cavitator_diameter"], sigma):.4f} m, L_k '
        f'{cav.half_length(d["cavitator_diameter"], sigma):.4f} m'
    )
    for label, x in (('fins', d['fin_root_x']), ('afterbody', d['length'] - d['aft_length'])):
        print(
            f'  r_c at the {label} (x = {x:.3f} m): '
            f'{cav.section_radius(d["cavitator_diameter"], sigma, x):.4f} m'
        )
    tr = trim(d, env=env)
    print(tr.summary())
    ld = loads(vehicle_from_design(d, env), trim_state(list(tr.vector)), trim_control(tr.vector))
    print('Loads at the nominal level trim (body axes, N and N m about the nose):')
    for k in ld['forces']:
        f, m = np.array(ld['forces'][k], float), np.array(ld['moments'][k], float)
        print(
            f'  {k:10s} force {np.array2string(f, precision=2, suppress_small=True):34s} '
            f'moment {np.array2string(m, precision=2, suppress_small=True)}'
        )
    print(f'  range {BREGUET_A0 * d["speed"] * mp.mass / tr.thrust:.2f} m (reference 638.7 m)')
    return 0


def _trim(args):
    from scmdao.core.errors import writable_file
    from scmdao.problem.case import load_case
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


def _display(args):
    """The progress display of a command (None with ``--quiet``): live in a terminal."""
    from contextlib import nullcontext

    if args.quiet:
        return nullcontext()
    from scmdao.core.progress import Display

    return Display(verbose=getattr(args, 'verbose', False))


def _run(args):
    from scmdao.core.errors import writable_dir
    from scmdao.problem.case import load_case

    case = load_case(args.case)
    out = args.out or default_out(case.name)
    writable_dir('--out', out)  # checked before the model is imported (run_study checks again)
    if args.n2_dir is not None:
        writable_dir('--n2-dir', args.n2_dir)
    from scmdao.problem.study import run_study

    if case.sweep is not None:
        from scmdao.problem.study import run_sweep

        if args.resume:
            raise InputError(
                f'--resume: case {case.name!r} is a sweep; allowed: --resume of a single '
                f'study (resume one point with scmdao run on a case of that T_max)'
            )

        with _display(args) as display:
            rows = run_sweep(
                case,
                out,
                args.quiet,
                args.n2_dir,
                reports=args.reports,
                allow_large=args.yes,
                progress=display,
            )
        from scmdao.core.parallel import world_comm

        world = world_comm()
        if world is not None and world.rank != 0:
            return 0 if any(r['success'] for r in rows) else 1
        print((Path(out) / 'sweep.md').read_text())
        print(f'wrote {out}/sweep.json, {out}/sweep.md and one directory per T_max')
        return 0 if any(r['success'] for r in rows) else 1
    with _display(args) as display:
        s = run_study(
            case,
            out,
            quiet=args.quiet,
            n2_dir=args.n2_dir,
            resume=args.resume,
            reports=args.reports,
            allow_large=args.yes,
            progress=display,
        )
    if s is None:  # an MPI rank other than 0: rank 0 reports
        return 0
    report = Path(out) / 'report.md'
    text = report.read_text()
    start = text.find('## Performance')
    print(text[start : text.find('## Constraints')].strip())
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


def _map(args):
    from scmdao.maps.run import run_map
    from scmdao.problem.case import load_case

    case = load_case(args.case)
    nx, ny = args.grid
    ranges = {k: getattr(args, k) for k in ('x_range', 'y_range') if getattr(args, k) is not None}
    with _display(args) as display:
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
            progress=display,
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


def _maneuver(args):
    from scmdao.core.errors import writable_dir
    from scmdao.core.interrupt import interruptible
    from scmdao.core.rundir import locked
    from scmdao.maneuver.io import plot_maneuver, save_result
    from scmdao.maneuver.solve import maneuver
    from scmdao.problem.case import load_case

    case = load_case(args.case)
    man = case.maneuver or {}
    heading = args.heading if args.heading is not None else man.get('heading_change_deg', 40.0)
    intervals = args.intervals
    if intervals is None:
        intervals = man.get('intervals', DEFAULT_INTERVALS)
    key = '--intervals' if args.intervals is not None else 'constraints.maneuver.intervals'
    check('intervals', intervals, key, allow_large=args.yes)
    out = writable_dir('--out', args.out or default_out(case.name, '_maneuver'))
    from scmdao.maneuver.transcription import ManeuverError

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


def _plot(args):
    from scmdao.core.errors import writable_dir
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
    from scmdao.core.recording import driver_cases
    from scmdao.geometry.design import DESIGN_VARIABLES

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


def _n2(args):
    from scmdao.core.errors import writable_dir
    from scmdao.problem.builder import build_problem
    from scmdao.problem.case import load_case
    from scmdao.problem.n2 import write_n2
    from scmdao.problem.xdsm import write_xdsm

    cases = [load_case(path) for path in args.cases]  # every case checked before any is built
    writable_dir('--out', args.out)
    for case in cases:
        if args.map:
            from scmdao.maps.model import build_map_problem, map_grid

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


def _xdsm(args):
    from scmdao.core.errors import writable_dir
    from scmdao.problem.builder import build_problem
    from scmdao.problem.case import load_case
    from scmdao.problem.xdsm import write_xdsm

    cases = [load_case(path) for path in args.cases]  # every case checked before any is built
    writable_dir('--out', args.out)
    for case in cases:
        print(f'wrote {write_xdsm(build_problem(case), args.out, case.name)}')
    return 0


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``scmdao: <what is wrong>``, exit code 2."""

    def error(self, message):
        """Print the error as one line and exit with status 2."""
        print(f'{self.prog}: {message}', file=sys.stderr)
        raise SystemExit(2)


def _fail(err):
    """Print an input error as one line and return exit status 2."""
    text = ' '.join(str(err).split())
    print(f'scmdao: {text}', file=sys.stderr)
    return 2


def _float(option, text):
    from scmdao.core.errors import number

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number') from None
    try:
        return number(option, v)
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _positive(option):
    def parse(text):
        v = _float(option, text)
        if v <= 0.0:
            raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number > 0')
        return v

    return parse


def _at_least(option, minimum):
    def parse(text):
        v = _float(option, text)
        if v < minimum:
            raise argparse.ArgumentTypeError(f'{option} {text!r} must be a number >= {minimum:g}')
        return v

    return parse


def _int_at_least(option, minimum):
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


def _grid(text):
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
    return [_float(option, p) for p in parts]


def _times(text):
    vals = _float_list('--tmax', text, '5.5,4.5')
    if any(v <= 0.0 for v in vals):
        raise argparse.ArgumentTypeError(f'--tmax {text!r}: every time must be > 0 s')
    return vals


def _range(option):
    def parse(text):
        vals = _float_list(option, text, '0.03,0.09')
        if len(vals) != 2 or not vals[0] < vals[1]:
            raise argparse.ArgumentTypeError(
                f'{option} {text!r} must be LOWER,UPPER with LOWER < UPPER'
            )
        return tuple(vals)

    return parse


def _front(args):
    from scmdao.problem.case import load_case
    from scmdao.problem.front import parse_tmax

    values = parse_tmax(args.tmax)  # checked before the case and the model load
    case = load_case(args.case)
    if case.maneuver is None:
        raise InputError(
            f'{args.case}: case {case.name!r} has no maneuver constraint; allowed: a case with '
            '[constraints] maneuver = {...}'
        )
    out = args.out or default_out(case.name, '_front')
    from scmdao.core.errors import writable_dir

    writable_dir('--out', out)
    from scmdao.problem.front import run_front

    with _display(args) as display:
        rows = run_front(
            case,
            out,
            values,
            args.quiet,
            fallback=not args.no_fallback,
            allow_large=args.yes,
            progress=display,
            refine=args.refine,
            range_tol=args.range_tol,
            knee_width=args.knee_width,
            bracket_width=args.bracket_width,
        )
    print((Path(out) / 'front.md').read_text())
    print(f'wrote {out}/front.json, {out}/front.md, {out}/front.png and one directory per run')
    return 0 if any(r['success'] for r in rows) else 1


def _progress_flags(p):
    """``--quiet`` and ``--verbose`` of a command that runs studies."""
    shown = p.add_mutually_exclusive_group()
    shown.add_argument(
        '--quiet', action='store_true', help='no progress lines (DIR/run.log has them all)'
    )
    shown.add_argument(
        '--verbose',
        action='store_true',
        help='print every driver iteration (a live status line per stage otherwise; '
        'DIR/run.log has every iteration either way)',
    )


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
    debug_help = 'show the traceback of an error (for bug reports)'
    reports_help = (
        "write OpenMDAO's reports (N2, scaling, optimizer, total coloring, inputs) into "
        'DIR/<problem>_out/reports'
    )
    # --debug before or after the subcommand: the subcommand's copy has no default, so that it
    # does not reset the value that ``scmdao --debug run ...`` set
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument('--debug', action='store_true', default=argparse.SUPPRESS, help=debug_help)
    large = argparse.ArgumentParser(add_help=False)  # the commands that start long runs
    large.add_argument(
        '--yes',
        action='store_true',
        help='start a run above a soft limit of its size (grid, intervals, sweep, front, '
        'samples; docs/studies.md, "Limits"), after its estimate of time and memory',
    )
    parser = _Parser(
        prog='scmdao',
        description='Configuration optimization of a supercavitating vehicle with OpenMDAO.',
        epilog='exit status: 0 ok, 1 optimization failed or infeasible, 2 bad input, '
        '4 disk full, 130/143 interrupted (SIGINT/SIGTERM)',
    )
    parser.add_argument('--debug', action='store_true', help=debug_help)
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    p = sub.add_parser(
        'info', help='nominal vehicle: mass properties, cavity, trim and loads', parents=[common]
    )
    p.set_defaults(func=_info)
    p = sub.add_parser('trim', parents=[common], help="lowest-thrust trim of a case's start design")
    p.add_argument('case', help='case file (TOML)')
    p.add_argument(
        '--speed', type=_positive('--speed'), default=None, help="speed (m/s); default the case's"
    )
    p.add_argument(
        '--load-factor',
        type=_at_least('--load-factor', 1.0),
        default=1.0,
        help='load factor of a level turn (>= 1)',
    )
    p.add_argument('--json', default=None, help='also write the trim to this JSON file')
    p.set_defaults(func=_trim)
    p = sub.add_parser(
        'run', parents=[common, large], help='run a study: driver, recorder, summary, report, N2'
    )
    p.add_argument('case', help='case file (TOML)')
    p.add_argument('--out', default=None, help='output directory (default out/<case>)')
    _progress_flags(p)
    p.add_argument('--n2-dir', default='n2_diagrams', help='directory of the N2 diagram')
    p.add_argument(
        '--resume',
        action='store_true',
        help='continue an interrupted run from the last design recorded in '
        'DIR/cases.sql (kept as DIR/cases.part<k>.sql)',
    )
    p.add_argument('--reports', action='store_true', help=reports_help)
    p.set_defaults(func=_run)
    p = sub.add_parser(
        'map',
        parents=[common, large],
        help='design-space map over two design variables: range, T_mocp, feasible regions '
        '(in parallel under mpiexec)',
    )
    p.add_argument('case', help='case file (TOML)')
    p.add_argument('--grid', type=_grid, default=(21, 21), help='NxM grid (default 21x21)')
    p.add_argument('--x', default='cavitator_diameter', help='first map variable (d_c)')
    p.add_argument('--y', default='speed', help='second map variable (V)')
    p.add_argument(
        '--tmax',
        type=_times,
        default=None,
        help="T_max limits (s), comma-separated; default the case's",
    )
    p.add_argument(
        '--x-range',
        type=_range('--x-range'),
        default=None,
        help="LOWER,UPPER of x (default the case's bounds)",
    )
    p.add_argument(
        '--y-range',
        type=_range('--y-range'),
        default=None,
        help="LOWER,UPPER of y (default the case's bounds)",
    )
    p.add_argument('--out', default=None, help='output directory (default out/<case>_map)')
    p.add_argument('--quiet', action='store_true', help='no progress lines')
    p.add_argument(
        '--procs-per-model',
        type=_int_at_least('--procs-per-model', 1),
        default=1,
        help='MPI ranks per model copy (the points are spread over size / this copies)',
    )
    p.add_argument(
        '--resume',
        action='store_true',
        help='continue an interrupted map: keep DIR/cases.sql (as DIR/cases.part<k>.sql) and '
        'evaluate only the grid points it misses (same --grid, --x, --y, ranges and --tmax)',
    )
    p.add_argument('--reports', action='store_true', help=reports_help)
    p.set_defaults(func=_map)
    p = sub.add_parser(
        'maneuver',
        parents=[common, large],
        help="minimum-time heading change of a case's start design",
    )
    p.add_argument('case', help='case file (TOML)')
    p.add_argument(
        '--heading',
        type=_positive('--heading'),
        default=None,
        help='heading change (deg, > 0), default 40',
    )
    p.add_argument(
        '--intervals',
        type=_int_at_least('--intervals', 4),
        default=None,
        help=f'grid intervals (>= 4, default {DEFAULT_INTERVALS})',
    )
    p.add_argument('--out', default=None, help='output directory (default out/<case>_maneuver)')
    p.set_defaults(func=_maneuver)
    p = sub.add_parser(
        'plot',
        parents=[common],
        help="plots of a recorder file: a study's history and configuration, or a map's",
    )
    p.add_argument(
        'cases_sql',
        help="recorder file, e.g. a study's or a map's DIR/cases.sql (an MPI map's per-rank "
        'files DIR/cases.sql_<rank> are read together)',
    )
    p.add_argument(
        '--out', default=None, help='output directory (default: that of the recorder file)'
    )
    p.set_defaults(func=_plot)
    p = sub.add_parser(
        'front',
        parents=[common, large],
        help='range against T_max: the epsilon-constraint sweep, continued both ways',
    )
    p.add_argument('case', help='case file (TOML) with a maneuver constraint')
    p.add_argument(
        '--tmax', required=True, help='LO:HI:K, K limits from LO to HI seconds (e.g. 3:8:11)'
    )
    p.add_argument('--out', default=None, help='output directory (default out/<case>_front)')
    _progress_flags(p)
    p.add_argument(
        '--no-fallback',
        action='store_true',
        help='do not run the GlobalSearch driver at the edge of the infeasible bracket',
    )
    p.add_argument(
        '--refine',
        type=_int_at_least('--refine', 0),
        default=front_defaults.REFINE,
        help='at most N limits added by bisection at the knee and the infeasible bracket '
        f'(default {front_defaults.REFINE}; 0: the listed limits only)',
    )
    p.add_argument(
        '--range-tol',
        type=_positive('--range-tol'),
        default=front_defaults.RANGE_TOL,
        help='bisect neighbours whose optimal ranges differ by more than this (m, default '
        f'{front_defaults.RANGE_TOL:g})',
    )
    p.add_argument(
        '--knee-width',
        type=_positive('--knee-width'),
        default=front_defaults.KNEE_WIDTH,
        help=f'... while more than this apart (s, default {front_defaults.KNEE_WIDTH:g})',
    )
    p.add_argument(
        '--bracket-width',
        type=_positive('--bracket-width'),
        default=front_defaults.BRACKET_WIDTH,
        help='bisect the infeasible bracket while wider than this (s, default '
        f'{front_defaults.BRACKET_WIDTH:g})',
    )
    p.set_defaults(func=_front)
    p = sub.add_parser(
        'n2',
        parents=[common],
        help='write the N2 diagrams and XDSMs of cases (default n2_diagrams/)',
    )
    p.add_argument('cases', nargs='+', help='case files (TOML)')
    p.add_argument('--out', default='n2_diagrams', help='output directory')
    p.add_argument(
        '--map', action='store_true', help='the model of a map point instead (<case>_map.html)'
    )
    p.set_defaults(func=_n2)
    p = sub.add_parser(
        'xdsm',
        parents=[common],
        help="write the XDSM of cases' problems (<case>_xdsm.html, default n2_diagrams/)",
    )
    p.add_argument('cases', nargs='+', help='case files (TOML)')
    p.add_argument('--out', default='n2_diagrams', help='output directory')
    p.set_defaults(func=_xdsm)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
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


if __name__ == '__main__':
    sys.exit(main())
