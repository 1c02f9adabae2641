"""
Identification of the maneuver model on the reference's five published designs (SPEC section 12).

The data are the five designs of SPEC 12 (the nominal, A1 = B-relaxed, B-active, A2 = C-relaxed and
C-active optima of the reference, full design vectors) and their 40 deg turn times. For each
candidate structure of the maneuver model it

1. evaluates T at the five designs with the scalars on main (the study's own rule:
   `scmdao.api.maneuver` with its default starts). Main is the model of docs/model.md section 5:
   the cavitator limit at the reference's 4.5 deg, the memory-rotation limit calibrated on the
   nominal turn alone, so its T at the other four designs are predictions;
2. fits the candidate's free scalars (at most three, each a physical quantity bounded by a
   plausible range stated before the fit) by least squares on log T over the five designs
   (``scipy.optimize.least_squares``, bounded, finite differences of 2 % in log of the scalar);
3. refits on every four designs and predicts the fifth (leave-one-out), which is the evidence
   that the model predicts and does not interpolate.

It prints one table per candidate: each design's T, error of the fit and leave-one-out error,
and the changes A1 -> B-active and A2 -> C-active against the reference's (-1.3 % and +14.6 %).
Results go to ``--out`` (default ``out/identify_spec12``) as JSON, one file per candidate, written
as each finishes.

Run:  .venv/bin/python benchmarks/identify_spec12.py [--only NAME ...] [--jobs 2] [--no-loo]
"""

import argparse
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

os.environ.setdefault('OPENMDAO_REPORTS', '0')

from scmdao.maneuver.reference_designs import REFERENCE_DESIGNS, reference_design  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

#: SPEC 12: design changes from the nominal, and the reference's 40 deg turn time (s).
DESIGNS = REFERENCE_DESIGNS
NAMES = list(DESIGNS)
#: The reference's design changes: T(B-active)/T(A1) - 1 and T(C-active)/T(A2) - 1.
REFERENCE_CHANGES = {'A1->B_active': 5.4764 / 5.5508 - 1, 'A2->C_active': 4.3612 / 3.8070 - 1}

#: Free scalars a candidate may fit: (field, plausible range stated before any fit, why).
#: ``controls.X`` is a ControlLimits field, anything else a ManeuverLimits field.
SCALARS = {
    'max_memory_rotation': (
        'max_memory_rotation',
        (0.002, 0.02),
        'rotation of the body over its afterbody memory time, omega x_a / V (rad): 0.1 to 1 deg, '
        'small against the body-to-cavity clearance angle (about 30 mm over 4 m, 0.4 deg) '
        'times a few',
    ),
    'cavitator_angle_max': (
        'controls.cavitator_angle_max',
        (math.radians(2.0), math.radians(10.0)),
        'cavitator deflection limit (rad): 2 to 10 deg, the range of disk cavitators in the '
        'supercavitating-vehicle literature',
    ),
    'max_roll_rate': (
        'max_roll_rate',
        (0.5, 10.0),
        'roll rate limit (rad/s): 30 to 570 deg/s, the range of missile-class roll autopilots',
    ),
    'max_incidence': (
        'max_incidence',
        (0.002, 0.05),
        'body incidence and sideslip at the nose (rad): 0.1 to 3 deg, inside the cavity',
    ),
    'thrust_max': (
        'controls.thrust_max',
        (27000.0, 80000.0),
        'thrust cap (N): from above the reference reduced-set optima level thrust (1.45 x 18.3 kN) '
        'to 4.4 x the nominal cruise thrust',
    ),
}

#: Candidate structures: (what, why, fixed changes from main, free scalars).
CANDIDATES = {
    'both_fitted': (
        'the structure on main, both limits fitted: memory-rotation limit and cavitator limit',
        'docs/identification.md 13.2: the cavity memory bounds the rate, the cavitator the force',
        {},
        ('max_memory_rotation', 'cavitator_angle_max'),
    ),
    'cavitator_4.5deg': (
        'cavitator limit 4.5 deg, from the reference itself; memory-rotation limit fitted',
        "SPEC 12: the reference's A2 level trim holds the cavitator at exactly -4.5000 deg",
        {'controls.cavitator_angle_max': math.radians(4.5)},
        ('max_memory_rotation',),
    ),
    'cavitator_4.5deg_roll': (
        'cavitator limit 4.5 deg; memory rotation and roll rate fitted',
        'a bank-to-turn vehicle: the roll rate sets the time to bank, independent of speed',
        {'controls.cavitator_angle_max': math.radians(4.5)},
        ('max_memory_rotation', 'max_roll_rate'),
    ),
    'cavitator_4.5deg_incidence': (
        'cavitator limit 4.5 deg; memory rotation and incidence bound fitted',
        'the incidence bound sets how much fin lift a turn may use',
        {'controls.cavitator_angle_max': math.radians(4.5)},
        ('max_memory_rotation', 'max_incidence'),
    ),
    'cavitator_4.5deg_free_incidence': (
        'cavitator limit 4.5 deg, no incidence bound (0.3 rad); memory rotation fitted',
        'the body incidence in its cavity is bounded physically by the clearance and planing '
        'path constraints; the 0.01 rad bound is a choice of ours, not the reference',
        {'controls.cavitator_angle_max': math.radians(4.5), 'max_incidence': 0.3},
        ('max_memory_rotation',),
    ),
    'cavitator_4.5deg_thrust': (
        'cavitator limit 4.5 deg; memory rotation and thrust cap fitted',
        'the thrust cap is active in the reduced-set turns on main',
        {'controls.cavitator_angle_max': math.radians(4.5)},
        ('max_memory_rotation', 'thrust_max'),
    ),
}


def _limits(changes):
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS

    lim, ctl = {}, {}
    for k, v in changes.items():
        if k.startswith('controls.'):
            ctl[k.split('.', 1)[1]] = v
        else:
            lim[k] = v
    out = DEFAULT_MANEUVER_LIMITS
    if ctl:
        out = replace(out, controls=replace(out.controls, **ctl))
    return replace(out, **lim) if lim else out


def _solve(args):
    name, changes = args
    import scmdao.api as sc

    d = sc.make_design(reference_design(name))
    t0 = time.perf_counter()
    try:
        r = sc.maneuver(d, limits=_limits(changes))
    except Exception as err:  # noqa: BLE001 (a failed solve is a data point, recorded as such)
        return name, float('nan'), str(err)[:200], time.perf_counter() - t0
    return name, r.time, '', time.perf_counter() - t0


class Evaluator:
    """T at a set of designs for given scalars, memoized, solved on a pool of processes."""

    def __init__(self, pool, fixed, free):
        self.pool, self.fixed, self.free = pool, fixed, free
        self.memo, self.solves = {}, 0

    def changes(self, theta):
        """The limit changes of a vector of free scalars."""
        ch = dict(self.fixed)
        for s, v in zip(self.free, theta):
            ch[SCALARS[s][0]] = float(v)
        return ch

    def times(self, theta, names=NAMES):
        """T (s) at the named designs."""
        ch = self.changes(theta)
        key = tuple(sorted(ch.items()))
        todo = [n for n in names if (key, n) not in self.memo]
        for n, t, err, _ in self.pool.map(_solve, [(n, ch) for n in todo]):
            self.memo[(key, n)] = (t, err)
            self.solves += 1
        return np.array([self.memo[(key, n)][0] for n in names])


def fit(ev, names, theta0):
    """Least squares on log T over the named designs; the scalars in log space, bounded."""
    from scipy.optimize import least_squares

    lo = np.log([SCALARS[s][1][0] for s in ev.free])
    hi = np.log([SCALARS[s][1][1] for s in ev.free])
    ref = np.log([DESIGNS[n][1] for n in names])

    def residual(z):
        t = ev.times(np.exp(z), names)
        r = np.log(t) - ref
        return np.where(np.isfinite(r), r, 1.0)  # a failed solve counts as a 170 % miss

    z0 = np.clip(np.log(theta0), lo + 1e-9, hi - 1e-9)
    res = least_squares(residual, z0, bounds=(lo, hi), diff_step=0.02, xtol=1e-4, ftol=1e-6)
    return np.exp(res.x)


def study(name, pool, loo=True):
    """Evaluate, fit and cross-validate one candidate; the record."""
    what, why, fixed, free = CANDIDATES[name]
    ev = Evaluator(pool, fixed, free)
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS

    def on_main(s):
        field = SCALARS[s][0]
        if field.startswith('controls.'):
            return getattr(DEFAULT_MANEUVER_LIMITS.controls, field.split('.', 1)[1])
        return getattr(DEFAULT_MANEUVER_LIMITS, field)

    theta_main = np.array([on_main(s) for s in free])
    t0 = time.perf_counter()
    rec = {'candidate': name, 'what': what, 'why': why, 'fixed': fixed, 'free': list(free)}
    rec['ranges'] = {s: SCALARS[s][1] for s in free}
    rec['T_main_scalars'] = dict(zip(NAMES, ev.times(theta_main).tolist()))
    theta = fit(ev, NAMES, theta_main)
    rec['fit'] = dict(zip(free, theta.tolist()))
    t_fit = ev.times(theta)
    rec['T_fit'] = dict(zip(NAMES, t_fit.tolist()))
    rec['error_fit'] = {n: t / DESIGNS[n][1] - 1 for n, t in zip(NAMES, t_fit)}
    if loo:
        rec['loo'] = {}
        for k, n in enumerate(NAMES):
            rest = [m for m in NAMES if m != n]
            th = fit(ev, rest, theta)
            t = float(ev.times(th, [n])[0])
            rec['loo'][n] = {'theta': th.tolist(), 'T': t, 'error': t / DESIGNS[n][1] - 1}
    rec['changes'] = {
        'A1->B_active': t_fit[2] / t_fit[1] - 1,
        'A2->C_active': t_fit[4] / t_fit[3] - 1,
    }
    rec['solves'] = ev.solves
    rec['wall_s'] = time.perf_counter() - t0
    return rec


def report(rec):
    """The candidate's table, as Markdown."""
    lines = [f'### {rec["candidate"]}: {rec["what"]}', '', f'Why: {rec["why"]}.', '']
    fit_s = ', '.join(f'{k} = {v:.6g}' for k, v in rec['fit'].items())
    rng = ', '.join(f'{k} in [{a:.4g}, {b:.4g}]' for k, (a, b) in rec['ranges'].items())
    lines += [f'Fitted: {fit_s} (ranges stated before the fit: {rng}).', '']
    lines += [
        '| design | reference T (s) | T, scalars of main (s) | T, fit (s) | error | LOO error |'
    ]
    lines += ['|---|---:|---:|---:|---:|---:|']
    for n in NAMES:
        loo = rec.get('loo', {}).get(n)
        lines.append(
            f'| {n} | {DESIGNS[n][1]:.4f} | {rec["T_main_scalars"][n]:.3f} | {rec["T_fit"][n]:.3f}'
            f' | {100 * rec["error_fit"][n]:+.1f} % | '
            + (f'{100 * loo["error"]:+.1f} %' if loo else '')
            + ' |'
        )
    ch = rec['changes']
    lines += [
        '',
        f'A1 -> B-active: {100 * ch["A1->B_active"]:+.1f} % (reference '
        f'{100 * REFERENCE_CHANGES["A1->B_active"]:+.1f} %); A2 -> C-active: '
        f'{100 * ch["A2->C_active"]:+.1f} % (reference '
        f'{100 * REFERENCE_CHANGES["A2->C_active"]:+.1f} %). {rec["solves"]} maneuver solves, '
        f'{rec["wall_s"]:.0f} s.',
        '',
    ]
    return '\n'.join(lines)


def estimates():
    """
    The two limiting regimes of a turn, estimated at the five designs (docs/identification.md 13.5).

    Force-limited: the cavitator's body-normal force D_N sin(delta_N,max) balances the moment of
    everything aft (fins, planing), so the largest lateral force is D_N sin(delta_N,max)
    x_fin / (x_fin - x_cm), and T ~ m V / that. Rate-limited: the memory-rotation limit allows a
    turn rate proportional to V / x_a, so T ~ x_a / V. Both as ratios to the nominal, beside the
    reference's T / T_nominal.
    """
    import scmdao.api as sc

    rows = []
    for n in NAMES:
        d = sc.make_design(reference_design(n))
        v = sc.vehicle_from_design(d)
        sigma = float(sc.cavitation_number(d.speed, v.env))
        drag = 0.5 * 1000.0 * d.speed**2 * math.pi * d.cavitator_diameter**2 / 4
        drag *= float(sc.drag_coefficient(sigma))
        lever = d.fin_root_x / (d.fin_root_x - float(v.x_cm))
        force = float(v.mass) * d.speed / (drag * lever)
        rate = float(v.afterbody_x) / d.speed
        rows.append((n, float(v.mass), float(v.x_cm), drag, lever, force, rate))
    f0, r0 = rows[0][5], rows[0][6]
    t0 = DESIGNS['nominal'][1]
    print(
        '| design | m (kg) | x_cm (m) | D_N (N) | x_fin / (x_fin - x_cm) '
        '| force-limited T / T_nom | rate-limited T / T_nom (x_a / V) | reference T / T_nom |'
    )
    print('|---|---:|---:|---:|---:|---:|---:|---:|')
    for n, m, xcm, drag, lever, force, rate in rows:
        print(
            f'| {n} | {m:.1f} | {xcm:.3f} | {drag:,.0f} | {lever:.2f} | {force / f0:.3f} | '
            f'{rate / r0:.3f} | {DESIGNS[n][1] / t0:.3f} |'
        )


def main():
    """Run the candidates named (default all) and print their tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--only', nargs='*', default=None, choices=list(CANDIDATES))
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--no-loo', action='store_true')
    ap.add_argument('--out', default=str(ROOT / 'out' / 'identify_spec12'))
    ap.add_argument('--estimates', action='store_true', help='print the regime estimates only')
    a = ap.parse_args()
    if a.estimates:
        estimates()
        return
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(a.jobs) as pool:
        for name in a.only or list(CANDIDATES):
            rec = study(name, pool, loo=not a.no_loo)
            tmp = out / f'{name}.json.tmp'
            tmp.write_text(json.dumps(rec, indent=1))
            tmp.replace(out / f'{name}.json')
            print(report(rec), flush=True)


if __name__ == '__main__':
    main()
