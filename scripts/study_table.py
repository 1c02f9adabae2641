"""
The results table of the studies, read back from their run folders.

For each study it reads ``DIR/summary.json`` and the recorder ``DIR/cases.sql`` that
``scmdao run cases/NAME.toml --out DIR`` wrote, and prints one Markdown row: range, maneuver
time, speed, thrust, mass, cavitator diameter, the constraints active at the optimum (an
inequality within 1e-6 of its bound, relative to max(1, |bound|), in the recorder's own
units and bounds; a trim's control at its limit counts as active) and the design variables at
a bound.

Run:  .venv/bin/python scripts/study_table.py [--out-root out] [NAME ...]
"""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault('OPENMDAO_REPORTS', '0')

STUDIES = ('a1_reduced', 'a2_full', 'b_relaxed', 'b_active', 'c_relaxed', 'c_active')
#: A constraint is active when it is this close to its bound, relative to max(1, |bound|).
ACTIVE_TOL = 1e-6


def _active_constraints(folder, design):
    """Names of the inequality constraints at a bound in the recorded case nearest the optimum."""
    import openmdao.api as om

    from scmdao.core.violation import bound_array

    reader = om.CaseReader(str(folder / 'cases.sql'))
    meta = reader.problem_metadata['variables']
    best, best_gap = None, np.inf
    for name in reader.list_cases('driver', out_stream=None):
        case = reader.get_case(name)
        if not case.success:
            continue
        dvs = case.get_design_vars(scaled=False)
        gap = max(
            abs(float(np.ravel(dvs[k])[0]) - v) / max(1.0, abs(v))
            for k, v in design.items()
            if k in dvs
        )
        if gap < best_gap:
            best, best_gap = case, gap
    if best is None:
        return ['(no successful case recorded)']
    active = []
    # the constraints, then the trims' controls (design variables of the trim groups, whose
    # bounds are the control limits shared with the maneuver: docs/model.md 3.5)
    trim_controls = {
        k: v for k, v in best.get_design_vars(scaled=False).items() if '.' in k and k in meta
    }
    for name, value in {**best.get_constraints(scaled=False), **trim_controls}.items():
        m = meta.get(name, {})
        if m.get('equals') is not None:
            continue
        v = np.ravel(value)
        for side in ('lower', 'upper'):
            # NaN where an entry has no bound (None, or OpenMDAO's INF_BOUND), so never active
            b = bound_array(m.get(side), v.size)
            hit = np.abs(v - b) <= ACTIVE_TOL * np.maximum(1.0, np.abs(b))
            if hit.any():
                idx = np.flatnonzero(hit)
                tag = name if v.size == 1 else f'{name}[{",".join(map(str, idx))}]'
                active.append(f'{tag} ({side})')
    return active


def main(argv=None):
    """Print the table; exit code 2 when a run folder is missing."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('names', nargs='*', default=list(STUDIES), help='studies (default: all six)')
    ap.add_argument('--out-root', default='out', help='folder holding one run folder per study')
    args = ap.parse_args(argv)
    print(
        '| study | D (m) | T_mocp (s) | V (m/s) | delta_T (N) | m (kg) | d_c (mm) '
        '| active constraints | design variables at a bound |'
    )
    print('|---|---:|---:|---:|---:|---:|---:|---|---|')
    for name in args.names:
        folder = Path(args.out_root) / name
        try:
            s = json.loads((folder / 'summary.json').read_text())
        except (OSError, ValueError) as e:
            print(f'{name}: no readable {folder / "summary.json"} ({e})', file=sys.stderr)
            return 2
        p, d = s['performance'], s['design']
        t = p.get('maneuver_time_s')
        status = '' if s['success'] and s['feasible'] else ' (not feasible)'
        print(
            f'| {name}{status} | {p["range_m"]:.1f} | {"n/a" if t is None else f"{t:.3f}"} '
            f'| {d["speed"]:.2f} | {p["thrust_N"]:.1f} | {p["mass_kg"]:.2f} '
            f'| {1000 * d["cavitator_diameter"]:.2f} '
            f'| {", ".join(_active_constraints(folder, d)) or "none"} '
            f'| {", ".join(s.get("active_bounds") or []) or "none"} |'
        )
    return 0


if __name__ == '__main__':
    sys.exit(main())
