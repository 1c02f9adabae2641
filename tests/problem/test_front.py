"""
The T_max front (`scmdao.problem.front`): parsing, the two continuations, the best feasible
design per limit, the refinement at the knee and the infeasible bracket, the GlobalSearch
fallback at the bracket's edge, the slope checks against the secants, and the files. The
optimization of each point is replaced by a synthetic one with a known answer, so the
orchestration is checked exactly (the real front of the full design set is
docs/figures/front_c_sweep.png).
"""

import json
import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import pytest  # noqa: E402

from scmdao.cli import main  # noqa: E402
from scmdao.core.errors import InputError  # noqa: E402
from scmdao.problem.case import check_case, load_case  # noqa: E402
from scmdao.problem.front import parse_tmax, run_front  # noqa: E402
from scmdao.problem.front_report import slope_checks  # noqa: E402
from tests.cli import run_here  # noqa: E402


def test_parse_tmax():
    assert parse_tmax('3:8:11') == pytest.approx([3.0 + 0.5 * i for i in range(11)])
    for bad in ('3:8', '3:8:1', '8:3:4', '0:3:4', 'a:b:c', '3:8:2.5', '3:inf:3', '3:8:4:5'):
        with pytest.raises(InputError) as err:
            parse_tmax(bad)
        assert len(str(err.value).splitlines()) == 1 and 'LO:HI:K' in str(err.value)


def test_bad_front_options_exit_2_in_one_line(capsys):
    assert main(['front', 'cases/c_sweep.toml', '--tmax', '3:x:4']) == 2
    assert main(['front', 'cases/a1_reduced.toml', '--tmax', '3:8:3']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and '--tmax' in err[0] and 'no maneuver constraint' in err[1]


class Synthetic:
    """
    A stand-in for one optimization at T_max: the design T = min(tmax, 3.8), D falling
    linearly below 3.8 s (slope 40 m/s), no design below 3.2 s; the tightening run at 6 s ends
    on a worse local optimum (900 m), and GlobalSearch finds T = 3.1 s at 3.2 s.
    """

    def __init__(self):
        self.calls, self.names = [], []

    def __call__(self, case, out, quiet):
        tmax = case.maneuver['max_time']
        driver = case.driver['name']
        check_case(case)  # what run_study checks first: the point is a valid case
        self.calls.append((tmax, dict(case.design), driver))
        self.names.append(case.name)
        out.mkdir(parents=True, exist_ok=True)
        if driver == 'GlobalSearch':
            ok, t = tmax >= 3.15, 3.1
        else:
            ok, t = tmax >= 3.25, min(tmax, 3.8)
        if not ok:
            return {'success': False, 'performance': {'range_m': None}}
        d = 1578.5 - 40.0 * max(3.8 - t, 0.0)
        worse = tmax == 6.0 and len(self.calls) <= 3  # the tightening direction's third run
        if worse:
            d, t = 900.0, 5.0
        slope = 40.0 if t >= tmax - 1e-9 and tmax < 3.8 else 0.0
        return {
            'success': True,
            'performance': {'range_m': d, 'maneuver_time_s': t},
            'sensitivities': {'dD_dTmax_m_per_s': slope, 'kkt_residual': 1e-12},
            'design': {'speed': 100.0 + t},
        }


def test_front_keeps_the_best_feasible_design_of_both_directions_and_marks_infeasible(tmp_path):
    case = load_case('cases/c_sweep.toml')
    fake = Synthetic()
    rows = run_front(case, tmp_path, [3.0, 3.5, 4.0, 6.0, 7.0, 8.0], quiet=True, run=fake, refine=0)
    by = {r['max_time_s']: r for r in rows}
    # tightening runs 8, 7, 6, ... each from the previous optimum's design; then loosening
    order = [c[0] for c in fake.calls if c[2] != 'GlobalSearch']
    assert order == [8.0, 7.0, 6.0, 4.0, 3.5, 3.0, 3.0, 3.5, 4.0, 6.0, 7.0, 8.0]
    assert fake.calls[1][1]['speed'] == pytest.approx(103.8)  # started from the 8 s optimum
    # 6 s: the tightening run's 900 m local optimum loses to the designs found for 4 s and 7 s
    assert by[6.0]['range_m'] == pytest.approx(1578.5) and by[6.0]['success']
    # 3.5 s: the limit is active, and its own run's slope is reported
    assert by[3.5]['range_m'] == pytest.approx(1578.5 - 40.0 * 0.3)
    assert by[3.5]['dD_dTmax_m_per_s'] == 40.0 and by[3.5]['status'] == 'optimum'
    # 3.0 s: no continuation run met it; GlobalSearch, run there, did not either
    assert [c[0] for c in fake.calls if c[2] == 'GlobalSearch'] == [3.0]
    assert not by[3.0]['success'] and by[3.0]['range_m'] is None
    assert 'infeasible' in by[3.0]['status']
    ranges = [r['range_m'] for r in rows if r['success']]
    assert ranges == sorted(ranges)  # never rising as T_max tightens
    saved = json.loads((tmp_path / 'front.json').read_text())
    assert saved['front'] == json.loads(json.dumps(rows))
    assert len(saved['runs']) == 13
    assert '**infeasible**' in (tmp_path / 'front.md').read_text()
    assert (tmp_path / 'front.png').stat().st_size > 10_000


def test_global_search_fallback_fills_a_limit_continuation_missed(tmp_path):
    fake = Synthetic()
    rows = run_front(
        load_case('cases/c_sweep.toml'), tmp_path, [3.2, 4.0], quiet=True, run=fake, refine=0
    )
    r = rows[0]
    assert r['success'] and r['found_by']['direction'] == 'global'
    assert r['maneuver_time_s'] == 3.1 and r['range_m'] == pytest.approx(1578.5 - 40.0 * 0.7)
    # every run has a problem name of its own (OpenMDAO warns of a name used twice)
    assert len(set(fake.names)) == len(fake.names) == 5, fake.names
    # without the fallback the same limit is infeasible
    rows = run_front(
        load_case('cases/c_sweep.toml'),
        tmp_path / 'b',
        [3.2, 4.0],
        quiet=True,
        run=Synthetic(),
        fallback=False,
        refine=0,
    )
    assert not rows[0]['success']


def test_refinement_resolves_the_knee_and_the_infeasible_bracket(tmp_path):
    # Synthetic: D* = 1578.5 - 40 (3.8 - T_max) from 3.25 to 3.8 s (continuation), flat above;
    # continuation finds nothing below 3.25 s, GlobalSearch a design of T = 3.1 s
    fake = Synthetic()
    rows = run_front(
        load_case('cases/c_sweep.toml'),
        tmp_path,
        [3.0, 5.5, 8.0],
        quiet=True,
        run=fake,
        refine=16,
        knee_width=0.1,
    )
    t = [r['max_time_s'] for r in rows]
    assert t == sorted(t) and {3.0, 5.5, 8.0} <= set(t)
    added = [r['max_time_s'] for r in rows if r['added']]
    assert 0 < len(added) <= 16 and all(
        r['added'] == (r['max_time_s'] not in (3.0, 5.5, 8.0)) for r in rows
    )
    # every added limit is the midpoint of two limits known before it
    for x in added:
        assert any(abs(0.5 * (a + b) - x) < 1e-9 for a in t for b in t if a < x < b)
    # the knee (where D* changes, 3.1 to 3.8 s) holds at least four points; every
    # neighbouring pair that differs by more than 1 m is at most 0.1 s apart
    knee = [r for r in rows if r['success'] and 3.1 < r['max_time_s'] < 3.8]
    assert len(knee) >= 4
    for a, b in zip(rows, rows[1:]):
        if a['success'] and b['success'] and abs(a['range_m'] - b['range_m']) > 1.0:
            assert b['max_time_s'] - a['max_time_s'] <= 0.1 + 1e-12
    # the infeasible bracket: no design at or below its lower end, one at its upper, < 0.1 s
    lo = max(r['max_time_s'] for r in rows if not r['success'])
    hi = min(r['max_time_s'] for r in rows if r['success'])
    assert (
        lo < hi and hi - lo <= 0.1 and all(not r['success'] for r in rows if r['max_time_s'] <= lo)
    )
    assert 3.0 <= lo < 3.1 + 1e-9 <= hi  # GlobalSearch's design (T = 3.1 s) is the edge
    # GlobalSearch ran only at edges, each once, each tighter than the last
    g = [c[0] for c in fake.calls if c[2] == 'GlobalSearch']
    assert g == sorted(set(g), reverse=True) and g[-1] == lo
    # each range is the synthetic front's value where the limit binds
    for r in knee:
        if r['max_time_s'] >= 3.25:
            assert r['range_m'] == pytest.approx(1578.5 - 40.0 * (3.8 - r['max_time_s']))
    # the multiplier slopes agree with the secants wherever the front is smooth
    for r in rows:
        if r['success'] and 3.3 < r['max_time_s'] < 3.75:
            assert r['slope_check']['agrees'], r
    md = (tmp_path / 'front.md').read_text()
    assert f'no design was found at T_max = {lo:g} s and below' in md and '(added)' in md
    assert (tmp_path / 'front.png').stat().st_size > 20_000


def test_refinement_is_bounded_before_it_starts(tmp_path):
    fake = Synthetic()
    run_front(load_case('cases/c_sweep.toml'), tmp_path, [3.0, 8.0], quiet=True, run=fake, refine=3)
    continuation = [c[0] for c in fake.calls if c[2] != 'GlobalSearch']
    # two runs per listed limit, at most two per added limit, and three limits added
    assert len(set(continuation)) == 2 + 3 and len(continuation) <= 4 + 2 * 3
    with pytest.raises(InputError, match='refine'):
        run_front(load_case('cases/c_sweep.toml'), tmp_path / 'b', [3.0, 8.0], run=fake, refine=-1)
    with pytest.raises(InputError, match='knee_width'):
        run_front(
            load_case('cases/c_sweep.toml'), tmp_path / 'c', [3.0, 8.0], run=fake, knee_width=0
        )
    # the listed and the added limits count against the front's limit (20, soft)
    with pytest.raises(InputError, match='refine'):
        run_front(load_case('cases/c_sweep.toml'), tmp_path / 'd', [3.0, 8.0], run=fake, refine=19)


def test_bad_refinement_options_exit_2_in_one_line():
    for bad in (
        ['--refine', '-1'],
        ['--refine', 'x'],
        ['--knee-width', '0'],
        ['--range-tol', 'nan'],
        ['--bracket-width', '-0.1'],
    ):
        p = run_here('front', 'cases/c_sweep.toml', '--tmax', '3:8:3', *bad)
        err = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(err) == 1 and bad[0] in err[-1], (bad, p.stderr)


def _row(t, d, tm, slope):
    return {
        'max_time_s': t,
        'success': d is not None,
        'range_m': d,
        'maneuver_time_s': tm,
        'dD_dTmax_m_per_s': slope,
    }


def test_slope_checks_against_hand_secants():
    # a concave front D = 1000 - 50 (4 - T)^2 below 4 s: the slope 100 (4 - T) lies between the
    # secants to the neighbours; at 3.5 s the secants are 125 and 75, the slope 50 (3.5) ...
    f = [_row(t, 1000.0 - 50.0 * (4.0 - t) ** 2, t, 100.0 * (4.0 - t)) for t in (3.0, 3.5, 4.0)]
    c = slope_checks([_row(2.5, None, None, None), *f, _row(5.0, 1000.0, 4.0, 0.0)])
    assert c[0] is None
    assert c[1]['secants'] == [None, pytest.approx(75.0)] and c[1]['agrees']
    assert c[2]['secants'] == [pytest.approx(75.0), pytest.approx(25.0)] and c[2]['agrees']
    assert c[3]['secants'] == [pytest.approx(25.0), 0.0] and c[3]['agrees']
    assert c[4]['agrees'] and c[4]['secants'] == [0.0, None]
    # a limit met to 3e-4 s with a zero multiplier, between secants of 40 m/s: degenerate
    c = slope_checks(
        [_row(3.0, 960.0, 3.0, 40.0), _row(3.5, 980.0, 3.4997, 0.0), _row(4.0, 1000.0, 4.0, 40.0)]
    )
    assert c[1]['agrees'] is False and 'degenerate' in c[1]['reason']
    # a slope far above both secants: other local optima
    c = slope_checks(
        [_row(3.0, 960.0, 3.0, 40.0), _row(3.5, 980.0, 3.5, 400.0), _row(4.0, 1000.0, 4.0, 40.0)]
    )
    assert c[1]['agrees'] is False and 'local optim' in c[1]['reason']
    # no multiplier, or no feasible neighbour: nothing to compare
    c = slope_checks([_row(3.0, None, None, None), _row(3.5, 980.0, 3.5, None)])
    assert c[1]['agrees'] is None and 'no multiplier' in c[1]['reason']
