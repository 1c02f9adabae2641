"""
Identification study of the maneuver model's unpublished choices (docs/identification.md 13).

For each candidate choice, changed one at a time from the model on main, it measures the three
maneuver facts of SPEC sections 10-11:

- T_mocp of the nominal vehicle (reference 4.99 s);
- T_mocp at our A1 optimum over the nominal's (reference 5.55 / 4.99 = 1.11);
- T_mocp at our A2 optimum over the nominal's (reference 0.763).

The A1 and A2 optima are those of the cases ``cases/a1_reduced.toml`` and ``cases/a2_full.toml``
(re-optimized for a candidate that changes the level-trim model, i.e. the environment; a
control-limit candidate is flagged where it would cut the optimum's level trim). Each maneuver is
solved with `scmdao.api.maneuver` and its default cold starts. The active limits of the nominal
maneuver are listed from its multipliers.

Run:  .venv/bin/python benchmarks/identify_maneuver.py [--jobs 2] [--only NAME ...] [--out DIR]
"""

import argparse
import json
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np

os.environ.setdefault('OPENMDAO_REPORTS', '0')

REFERENCE = {'nominal': 4.99, 'A1': 1.11, 'A2': 0.763}
ROOT = Path(__file__).resolve().parents[1]

#: name -> (what it is, physical reason or source, changes). Changes are keyed ``controls.X``
#: (ControlLimits), ``maneuver.X`` (ManeuverLimits) or ``environment.X`` (Environment).
CANDIDATES = {
    'main': ('the model on main', 'docs/model.md sections 3 and 12', {}),
    'thrust_25kN': (
        'thrust cap 25 kN (before)',
        "the earlier cap, 1.36 x nominal cruise; excludes the reference's 1.4-1.45 x trims",
        {'controls.thrust_max': 25000.0},
    ),
    'thrust_60kN': (
        'thrust cap 60 kN',
        'a motor sized for 3.3 x nominal cruise thrust',
        {'controls.thrust_max': 60000.0},
    ),
    'cavitator_3.69deg': (
        'cavitator limit 3.6864 deg (before)',
        'the earlier calibration, made with the path limits scaled wrongly',
        {'controls.cavitator_angle_max': np.deg2rad(3.6864)},
    ),
    'cavitator_x0.8': (
        'cavitator limit x 0.8',
        'sensitivity to the calibrated limit',
        {'controls.cavitator_angle_max': ('x', 0.8)},
    ),
    'cavitator_x1.25': (
        'cavitator limit x 1.25',
        'sensitivity to the calibrated limit',
        {'controls.cavitator_angle_max': ('x', 1.25)},
    ),
    'cavitator_15deg': (
        'cavitator limit 15 deg (as the fins)',
        'the mechanical range of the fins (S6-S7 hold at any incidence)',
        {'controls.cavitator_angle_max': np.deg2rad(15.0)},
    ),
    'fins_10deg': (
        'fin limit 10 deg',
        'a smaller range of a ventilated wedge',
        {'controls.fin_angle_max': np.deg2rad(10.0)},
    ),
    'fins_25deg': (
        'fin limit 25 deg',
        'a larger range (the face model holds to 90 deg)',
        {'controls.fin_angle_max': np.deg2rad(25.0)},
    ),
    'incidence_0.005': (
        'incidence and sideslip 0.005 rad',
        'a tighter alignment of the body with its cavity',
        {'maneuver.max_incidence': 0.005},
    ),
    'incidence_0.02': (
        'incidence and sideslip 0.02 rad',
        'a looser alignment',
        {'maneuver.max_incidence': 0.02},
    ),
    'incidence_free': (
        'no incidence or sideslip bound (0.3 rad)',
        'only the cavity geometry (S22, S23, S25) keeps the body aligned',
        {'maneuver.max_incidence': 0.3},
    ),
    'speed_band_2pct': (
        'speed band +-2 %',
        'a tighter constant-speed turn',
        {'maneuver.speed_band': 0.02},
    ),
    'speed_band_10pct': (
        'speed band +-10 %',
        'a looser one',
        {'maneuver.speed_band': 0.10},
    ),
    'depth_band_0.1m': (
        'depth band +-0.1 m',
        'a flatter turn (sigma within 1 % of the design value at 78 m/s)',
        {'maneuver.depth_excursion': 0.1},
    ),
    'depth_band_0.4m': (
        'depth band +-0.4 m',
        'up to 0.1 m below the surface at 0.5 m running depth',
        {'maneuver.depth_excursion': 0.4},
    ),
    'roll_1.0': (
        'roll within +-1.0 rad',
        'a smaller bank',
        {'maneuver.max_roll': 1.0},
    ),
    'roll_rate_1': (
        'roll rate within +-1 rad/s',
        'a slow roll autopilot',
        {'maneuver.max_roll_rate': 1.0},
    ),
    'roll_rate_10': (
        'roll rate within +-10 rad/s',
        'a fast roll autopilot',
        {'maneuver.max_roll_rate': 10.0},
    ),
    'memory_rotation_x0.8': (
        'memory-rotation limit x 0.8',
        'sensitivity to the calibrated limit',
        {'maneuver.max_memory_rotation': ('x', 0.8)},
    ),
    'memory_rotation_x1.25': (
        'memory-rotation limit x 1.25',
        'sensitivity to the calibrated limit',
        {'maneuver.max_memory_rotation': ('x', 1.25)},
    ),
    'memory_rotation_free': (
        'no memory-rotation limit',
        'only the cavity geometry limits the body rates',
        {'maneuver.max_memory_rotation': 1.0},
    ),
    'plain_rate_limit': (
        'a plain body-rate limit |q|, |r| <= k V_nom / x_a,nom instead',
        'the same limit at the nominal design, but not scaled with the memory time',
        {'maneuver.max_memory_rotation': 1.0, 'maneuver.max_turn_rate': 'plain'},
    ),
    'no_planing_in_turn': (
        'no planing during the turn (h_p <= 0)',
        'S24 read as a path constraint: the turn stays fin-supported',
        {'maneuver.planing_depth_ratio': 1e-9},
    ),
    'running_depth_0.25m': (
        'running depth 0.25 m',
        'closer to the surface: a larger natural cavity (SPEC section 3)',
        {'environment.depth': 0.25},
    ),
    'running_depth_0.75m': (
        'running depth 0.75 m',
        'deeper: a smaller cavity, 18 mm of clearance at the nominal afterbody',
        {'environment.depth': 0.75},
    ),
}


def _limits(changes):
    from scmdao.geometry.design import nominal_design
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS

    lim = DEFAULT_MANEUVER_LIMITS
    groups = {'controls': {}, 'maneuver': {}}
    for key, value in changes.items():
        group, field = key.split('.', 1)
        if group not in groups:
            continue
        base = getattr(lim.controls if group == 'controls' else lim, field)
        if isinstance(value, tuple):  # ('x', factor): a factor on the value on main
            value = value[1] * base
        elif value == 'plain':  # the memory-rotation limit as a rate at the nominal design
            nom = nominal_design()
            value = lim.max_memory_rotation * nom['speed'] / (nom['length'] - nom['aft_length'])
        groups[group][field] = value
    return replace(lim, controls=replace(lim.controls, **groups['controls']), **groups['maneuver'])


def _environment(changes):
    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT

    env = {k.split('.', 1)[1]: v for k, v in changes.items() if k.startswith('environment.')}
    return replace(DEFAULT_ENVIRONMENT, **env)


@lru_cache(maxsize=8)
def _optimum(case_file, env):
    """The design of a study's optimum in an environment (re-run where it is not the default)."""
    from scmdao.api import load_case
    from scmdao.problem.study import run_study

    case = load_case(ROOT / case_file)
    case = replace(case, environment=env)
    with tempfile.TemporaryDirectory() as tmp:
        s = run_study(case, tmp, quiet=True, n2_dir=None)
    d = dict(case.design)
    d.update(s['design'])
    return d, s['controls']['thrust_N'], s['controls']['cavitator_deg']


def evaluate(name):
    """Measure the three maneuver facts for one candidate."""
    from scmdao.api import maneuver, nominal_design, trim
    from scmdao.maneuver.solve import maneuver_nlp

    what, why, changes = CANDIDATES[name]
    lim, env = _limits(changes), _environment(changes)
    t0 = time.perf_counter()
    designs = {'nominal': dict(nominal_design())}
    notes = []
    for key, case in (('A1', 'cases/a1_reduced.toml'), ('A2', 'cases/a2_full.toml')):
        d, thrust, cav = _optimum(case, env)
        designs[key] = d
        ctl = lim.controls
        if thrust > ctl.thrust_max or np.deg2rad(abs(cav)) > ctl.cavitator_angle_max:
            notes.append(f'{key} optimum trims outside these control limits')
    row = {'name': name, 'what': what, 'why': why, 'notes': notes}
    for key, d in designs.items():
        try:
            trim(d, env=env, limits=lim.controls)
            r = maneuver(d, env=env, limits=lim)
            row[key] = r.time
            if key == 'nominal':
                act = maneuver_nlp(env=env, limits=lim).limit_activity(r)
                row['active'] = sorted(k for k, a in act.items() if a['multiplier'] > 1e-6)
        except Exception as err:  # a failed solve is reported as failed, never as a number
            row[key] = None
            notes.append(f'{key}: {str(err).splitlines()[0][:90]}')
    tn = row['nominal']
    for key in ('A1', 'A2'):
        row[f'{key}_ratio'] = row[key] / tn if (tn and row[key]) else None
    row['wall_s'] = time.perf_counter() - t0
    return row


def _fmt(v, nd=3):
    return 'failed' if v is None else f'{v:.{nd}f}'


def table(rows):
    """The markdown table of the study."""
    lines = [
        '| candidate | T nominal (s) | T(A1) / T(nominal) | T(A2) / T(nominal) | '
        'active at the nominal turn | notes |',
        '|---|---:|---:|---:|---|---|',
        f'| reference | {REFERENCE["nominal"]} | {REFERENCE["A1"]} | {REFERENCE["A2"]} | | |',
    ]
    for r in rows:
        lines.append(
            f'| {r["what"]} | {_fmt(r["nominal"])} | {_fmt(r["A1_ratio"])} | '
            f'{_fmt(r["A2_ratio"])} | {", ".join(r.get("active", []))} | '
            f'{"; ".join(r["notes"])} |'
        )
    return '\n'.join(lines)


def main():
    """Run the study and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--jobs', type=int, default=2, help='worker processes (default 2)')
    ap.add_argument('--only', nargs='*', choices=sorted(CANDIDATES), help='candidates to run')
    ap.add_argument('--out', default='out/identify_maneuver', help='directory for the JSON')
    args = ap.parse_args()
    names = args.only or list(CANDIDATES)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = list(pool.map(evaluate, names))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'identify.json').write_text(json.dumps(rows, indent=2))
    print(table(rows))
    wall = time.perf_counter() - t0
    print(f'\n{len(rows)} candidates in {wall:.0f} s; wrote {out}/identify.json')


if __name__ == '__main__':
    main()
