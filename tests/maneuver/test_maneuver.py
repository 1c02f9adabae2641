"""The minimum-time maneuver: nominal figure, exact trims, path constraints, derivatives, errors."""

import json
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest

from scmdao.dynamics.limits import DEFAULT_LIMITS
from scmdao.maneuver import DEFAULT_INTERVALS
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.maneuver.result import ManeuverError
from scmdao.maneuver.solve import maneuver
from scmdao.trim.solve import trim
from tests.partials import check_component_partials

OTHER = {'cavitator_diameter': 0.07, 'speed': 85.0}


@pytest.fixture(scope='module')
def nominal():
    return maneuver()


def test_nominal_figure_and_exact_trims(nominal):
    r = nominal
    assert r.success
    # SPEC sections 10, 12: the nominal vehicle turns 40 deg at 78 m/s in 4.9927 s (calibrated:
    # the memory-rotation limit, docs/model.md section 5), within 2 %
    assert r.time == pytest.approx(4.9927, rel=0.02)
    # start and end are exact level trims of the same model
    assert r.trim_residual_norm[0] < 1e-8
    assert r.trim_residual_norm[1] < 1e-8
    assert r.states['yaw'][0] == 0.0
    assert np.rad2deg(r.states['yaw'][-1]) == pytest.approx(40.0, abs=1e-9)
    speed = np.sqrt(r.states['u'] ** 2 + r.states['v'] ** 2 + r.states['w'] ** 2)
    assert speed[0] == pytest.approx(78.0, rel=1e-9)
    assert speed[-1] == pytest.approx(78.0, rel=1e-9)
    assert abs(r.states['roll'][-1]) < 1e-9
    # the end state is the standalone trim's equilibrium: zero body rates
    for k in ('p', 'q', 'r'):
        assert abs(r.states[k][-1]) < 1e-8


def test_path_and_control_limits_hold(nominal):
    r = nominal
    assert r.path_violation < 1e-7
    lo, hi = DEFAULT_LIMITS.bounds()
    for i, (name, u) in enumerate(r.controls.items()):
        tol = 1e-8 * max(1.0, abs(hi[i]))  # IPOPT relaxes bounds by 1e-8 relative
        assert np.all(u >= lo[i] - tol) and np.all(u <= hi[i] + tol), name
    m = r.margins
    assert m['fin_immersion'].min() >= -1e-7
    assert m['cavity_clearance'].max() <= 1e-7
    assert m['planing_margin'].max() <= 1e-7


def test_other_design_solves_and_differs(nominal):
    r = maneuver(OTHER)
    assert r.success and r.path_violation < 1e-7
    assert r.trim_residual_norm[1] < 1e-8
    assert abs(r.time - nominal.time) > 1e-3


@pytest.mark.integration
def test_impossible_fixed_time_raises():
    # a coarse grid: what is checked is the failure's report, not the turn
    with pytest.raises(ManeuverError, match='IPOPT status'):
        maneuver(fixed_time=0.5, start_load_factors=(1.5,), intervals=10)


def test_design_that_cannot_trim_raises():
    # a 20 mm cavitator at 78 m/s: the cavity closes before the afterbody, no feasible trim
    with pytest.raises(ManeuverError, match='cannot trim'):
        maneuver({'cavitator_diameter': 0.02})


def test_component_raises_analysis_error():
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('m', Maneuver(), promotes=['*'])
    prob.setup()
    prob.set_val('cavitator_diameter', 0.02)
    with pytest.raises(om.AnalysisError, match='cannot trim'):
        prob.run_model()


#: A second design for the FD check. Not OTHER: at d_c = 70 mm, V = 85 m/s the cavity clearance
#: S22 is active with a multiplier of 1e-5 and T_mocp(d_c) bends sharply there (its slope goes
#: from -0.0252 to -0.0203 s/m within +-1e-5 relative; -lam_p, -0.02273, is their mean), which a
#: central difference cannot resolve.
FD_DESIGN = {'fin_span': 0.22, 'fin_root_x': 3.8}


@pytest.mark.parametrize(
    'values, rtol',
    # on FD_DESIGN -lam_p in d_c (-0.0206400 s/m) differs from the central difference
    # (-0.0206352, the same for steps of 1e-6 and 1e-5 relative) by 2.3e-4 relative: a bias of
    # the envelope derivative at the solver's tolerance, not FD noise (docs/model.md 12.1); every
    # other input agrees to 1e-4
    [
        pytest.param({}, 1e-4, id='nominal'),
        pytest.param(FD_DESIGN, 5e-4, id='fins22_x380', marks=pytest.mark.integration),
    ],
)
def test_component_partials_match_central_fd(values, rtol):
    """
    -lam_p against central finite differences of the optimal objective, every input.

    The derivative of a solution is that of its branch: the finite-difference points are solved
    from the base solution (``warm_start=True``), so that they stay on it. Cold solves 1e-5
    apart can end on neighbouring local minima that differ by up to 1e-4 s (docs/solver_notes.md
    12.5),
    which no difference quotient at that step survives.
    """
    prob = check_component_partials(
        Maneuver(warm_start=True),
        values,
        method='fd',
        form='central',
        step=1e-5,
        atol=1e-6,
        rtol=rtol,
        of=['maneuver_time'],
    )
    assert prob.get_val('maneuver_time')[0] > 0.0


def test_nominal_turn_uses_the_cavitator_to_its_limit(nominal):
    # the cavitator balances the tail fins' moment in the turn (docs/identification.md 13.2): it
    # reaches its limit (4.5 deg, SPEC 12), 1.7 times its level-trim deflection
    level = trim()
    assert DEFAULT_LIMITS.cavitator_angle_max == pytest.approx(np.deg2rad(4.5), rel=1e-15)
    assert DEFAULT_LIMITS.cavitator_angle_max > 1.6 * level.cavitator_angle
    assert np.abs(nominal.controls['cavitator_angle']).max() == pytest.approx(
        DEFAULT_LIMITS.cavitator_angle_max, rel=1e-6
    )


def test_grid_convergence_reduced(nominal):
    """Reduced form of the grid check, in the default suite: 20 -> 40 intervals within 1.5 %."""
    assert len(nominal.t) == DEFAULT_INTERVALS + 1 == 41
    assert abs(maneuver(intervals=20).time - nominal.time) / nominal.time < 0.015


@pytest.mark.slow
def test_grid_convergence_doubling_from_the_default(nominal):
    """The criterion (docs/model.md 12.6): doubling the default grid changes T by < 1 %."""
    doubled = maneuver(intervals=2 * DEFAULT_INTERVALS).time
    assert abs(doubled - nominal.time) / nominal.time < 0.01


@pytest.mark.integration
def test_cli_maneuver_writes_json_and_plot(tmp_path):
    import json

    from scmdao.cli import main

    assert (
        main(['maneuver', 'cases/nominal.toml', '--intervals', '20', '--out', str(tmp_path)]) == 0
    )
    data = json.loads((tmp_path / 'maneuver.json').read_text())
    assert data['success']
    assert data['states']['yaw']['units'] == 'rad'
    assert len(data['t_s']) == 21 and len(data['controls']['thrust']['values']) == 20
    assert (tmp_path / 'maneuver.png').stat().st_size > 20_000


def test_total_wall_time_bound_stops_the_cold_starts():
    """maneuver(max_wall_time=...) bounds the whole call: the running IPOPT solve is stopped."""
    import time

    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
    from scmdao.core.errors import InputError
    from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
    from scmdao.maneuver.solve import DEFAULT_INTERVALS, maneuver_nlp

    # built (and cached) first: the bound is then on the solves, about 2 s each on 40 intervals
    maneuver_nlp(DEFAULT_INTERVALS, DEFAULT_ENVIRONMENT, DEFAULT_OPTIONS, DEFAULT_MANEUVER_LIMITS)
    t0 = time.perf_counter()
    with pytest.raises(ManeuverError, match=r'maneuver\(max_wall_time=0.5\), was hit') as err:
        maneuver(max_wall_time=0.5)
    elapsed = time.perf_counter() - t0
    print(f'maneuver(max_wall_time=0.5) raised after {elapsed:.2f} s: {err.value}')
    assert elapsed < 1.5
    assert 'no further start was tried' in str(err.value)
    with pytest.raises(ManeuverError, match='no start was tried'):
        maneuver(max_wall_time=1e-9)
    with pytest.raises(InputError, match='max_wall_time'):
        maneuver(max_wall_time=0.0)


@pytest.mark.integration
def test_one_cold_start_unless_more_are_asked_for():
    """``starts=1`` stops at the first converged start; ``starts=3`` keeps the fastest."""
    from scmdao.maneuver.solve import START_LOAD_FACTORS

    one = maneuver(intervals=20, starts=1)
    first = maneuver(intervals=20, start_load_factors=START_LOAD_FACTORS[:1], starts=1)
    # the first guess converges on the nominal: the default call is that one solve
    assert one.time == first.time and one.iterations_total == first.iterations
    three = maneuver(intervals=20, starts=3)
    two = maneuver(intervals=20)  # the default: the faster of the first two converged starts
    assert one.iterations_total < two.iterations_total < three.iterations_total
    assert three.time <= two.time <= one.time
    singles = [
        maneuver(intervals=20, start_load_factors=(n,), starts=1).time for n in START_LOAD_FACTORS
    ]
    assert three.time == pytest.approx(min(singles), rel=1e-9)
    assert three.time <= one.time


def test_one_nlp_per_structure_however_it_is_asked_for():
    from scmdao.cavity.environment import DEFAULT_ENVIRONMENT
    from scmdao.dynamics.vehicle import DEFAULT_OPTIONS
    from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
    from scmdao.maneuver.solve import maneuver_nlp

    nlp = maneuver_nlp(20)
    assert maneuver_nlp(20, DEFAULT_ENVIRONMENT, DEFAULT_OPTIONS, DEFAULT_MANEUVER_LIMITS) is nlp
    assert maneuver_nlp(intervals=20, limits=DEFAULT_MANEUVER_LIMITS) is nlp


def test_the_study_level_trim_starts_the_maneuver_where_the_default_starts_miss():
    # a cheap optimum of C-active found by GlobalSearch (tests/data/level_trim_branch.json): its
    # level trim has the cavitator at its limit, a branch none of the standalone trim's four
    # default starts reaches (they end infeasible), so the maneuver could not start there
    data = json.loads(Path('tests/data/level_trim_branch.json').read_text())
    design, z = data['design'], np.array(data['level_trim'])
    with pytest.raises(ManeuverError, match='cannot trim in level flight'):
        maneuver(design, intervals=10)
    # (the maneuver's start trim is its own, an unknown of its NLP, started from that trim)
    r = maneuver(design, intervals=10, level_guess=z)
    assert r.success and r.trim_residual_norm[0] < 1e-8 and r.path_violation < 1e-6


def test_partials_at_inputs_not_computed_solve_there_and_leave_the_outputs():
    # compute_partials at inputs whose compute did not run (check_partials' base point after a
    # perturbation) solves there for the sensitivities, and leaves the model's outputs alone
    from scmdao.maneuver.maneuver_comp import _INPUTS

    prob = om.Problem(reports=False)
    prob.model.add_subsystem('m', Maneuver(intervals=10), promotes=['*'])
    prob.setup()
    prob.run_model()
    comp, t_nominal = prob.model.m, float(prob.get_val('maneuver_time')[0])
    other = {n: np.array([float(prob.get_val(n)[0])]) for n in _INPUTS}
    other['speed'] = other['speed'] * 1.02
    partials = {}
    comp.compute_partials(other, partials)
    direct = maneuver({n: v[0] for n, v in other.items()}, intervals=10)
    for n in _INPUTS:
        assert partials['maneuver_time', n] == pytest.approx(direct.sensitivity[n], rel=1e-6), n
    assert comp.result.time == pytest.approx(direct.time, rel=1e-8)
    assert float(prob.get_val('maneuver_time')[0]) == t_nominal  # the outputs stay as they were


def test_component_fails_the_analysis_of_a_design_the_geometry_cannot_realize():
    # a fin root ahead of the cone (fin_root_x < cone_length): a sampled or stepped design may
    # reach it inside a study; it is a failed analysis (recorded), never bad input that stops it
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('m', Maneuver(), promotes=['*'])
    prob.setup()
    prob.set_val('fin_root_x', 1.0)
    with pytest.raises(om.AnalysisError, match="'fin_root_x' = 1.0 m is outside"):
        prob.run_model()
    assert np.isnan(prob.get_val('maneuver_time')[0])
