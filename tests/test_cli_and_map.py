"""The command line and the level-flight design-space map."""

import json

import numpy as np
import pytest

from scmdao.cavity.environment import Environment
from scmdao.cli import main
from scmdao.geometry.design import nominal_design
from scmdao.performance.maps import level_flight_map, plot_level_flight_map


def test_cli_trim_nominal(tmp_path, capsys):
    out = tmp_path / 'trim.json'
    assert main(['trim', 'cases/nominal.toml', '--json', str(out)]) == 0
    data = json.loads(out.read_text())
    assert data['success']
    assert data['unknowns']['thrust'] == pytest.approx(18317.6, rel=1e-3)
    assert data['unknowns']['fin_angle_2'] == pytest.approx(-data['unknowns']['fin_angle_4'])
    assert 'thrust' in capsys.readouterr().out


def test_cli_run_writes_outputs(tmp_path, capsys):
    out = tmp_path / 'a1'
    assert (
        main(
            [
                'run',
                'cases/a1_reduced.toml',
                '--out',
                str(out),
                '--quiet',
                '--n2-dir',
                str(tmp_path / 'n2'),
            ]
        )
        == 0
    )
    summary = json.loads((out / 'summary.json').read_text())
    for key in (
        'case',
        'success',
        'design',
        'controls',
        'performance',
        'nominal',
        'constraints',
        'active_bounds',
        'n_model_evals',
        'wall_s',
    ):
        assert key in summary
    assert set(summary['controls']) >= {'thrust_N', 'cavitator_deg', 'fin_deg'}
    assert 'range D (m)' in capsys.readouterr().out


def test_cli_bad_case_is_refused(tmp_path, capsys):
    bad = tmp_path / 'bad.toml'
    bad.write_text('[design_variables.speed]\nlower = 100.0\nupper = 90.0\n')
    assert main(['run', str(bad), '--out', str(tmp_path / 'x')]) == 2
    assert 'lower 100.0 > upper 90.0' in capsys.readouterr().err
    assert not (tmp_path / 'x').exists()


def test_level_map_values_and_failures(tmp_path):
    env = Environment()
    dc = np.array([0.03, 0.08])
    v = np.array([78.0, 150.0])
    data = level_flight_map(nominal_design(), 'cavitator_diameter', dc, 'speed', v, env)
    assert data['range'].shape == (2, 2)
    # the nominal vehicle is the (v=78, dc=0.08) point: range 638.7 m, feasible
    assert data['range'][0, 1] == pytest.approx(638.7, rel=1e-3)
    assert data['feasible'][0, 1]
    # a 30 mm cavitator at 78 m/s: the cavity closes before the afterbody (S22 violated) or the
    # trim does not exist; either way the point is not feasible, and the map went on
    assert not data['feasible'][0, 0]
    ok = data['converged']
    assert np.all(np.isfinite(data['range'][ok]))
    assert len(data['errors']) == int((~ok).sum())
    feas = data['feasible']
    assert np.all(data['cavity_clearance'][feas] <= 1e-9)
    assert np.all(data['fin_immersion_min'][feas] >= -1e-9)
    plot_level_flight_map(data, tmp_path / 'map.png')
    assert (tmp_path / 'map.png').stat().st_size > 10_000
