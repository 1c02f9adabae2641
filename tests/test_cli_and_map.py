"""The command line."""

import json

import pytest

from scmdao.cli import main


def test_cli_trim_nominal(tmp_path, capsys):
    out = tmp_path / 'trim.json'
    assert main(['trim', 'cases/nominal.toml', '--json', str(out)]) == 0
    data = json.loads(out.read_text())
    assert data['success']
    assert data['unknowns']['thrust'] == pytest.approx(18317.6, rel=1e-3)
    assert data['unknowns']['fin_angle_2'] == pytest.approx(-data['unknowns']['fin_angle_4'])
    assert 'thrust' in capsys.readouterr().out


@pytest.mark.integration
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
