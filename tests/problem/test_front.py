"""
The T_max front (`scmdao.problem.front`): parsing, the two continuations, the best feasible
design per limit, the GlobalSearch fallback, infeasible limits, and the files. The optimization
of each point is replaced by a synthetic one with a known answer, so the orchestration is checked
exactly (the real front of the full design set is docs/figures/front_c_sweep.png).
"""

import json
import os

os.environ.setdefault('OPENMDAO_REPORTS', '0')

import pytest  # noqa: E402

from scmdao.cli import main  # noqa: E402
from scmdao.core.errors import InputError  # noqa: E402
from scmdao.problem.case import check_case, load_case  # noqa: E402
from scmdao.problem.front import parse_tmax, run_front  # noqa: E402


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
    rows = run_front(case, tmp_path, [3.0, 3.5, 4.0, 6.0, 7.0, 8.0], quiet=True, run=fake)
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
    rows = run_front(load_case('cases/c_sweep.toml'), tmp_path, [3.2, 4.0], quiet=True, run=fake)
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
    )
    assert not rows[0]['success']
