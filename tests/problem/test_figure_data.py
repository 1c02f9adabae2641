"""The figure data a study stores: the figures re-made from its folder are the run's."""

import json
import shutil
from dataclasses import asdict

import pytest

from scmdao.cavity.cavity import cavitation_number
from scmdao.cli import main
from scmdao.config.environment import DEFAULT_ENVIRONMENT
from scmdao.core.errors import InputError
from scmdao.problem.figure_data import FIGURES_KEY, figure_data, stored_figures

PLOTS = ('history.png', 'configuration.png')


@pytest.fixture
def a1(a1_study):
    """The session's A1 study (its folder is shared: a test that writes into it uses a copy)."""
    return a1_study.out, a1_study.summary


def test_scmdao_plot_remakes_the_run_s_figures_byte_for_byte(a1, tmp_path, capsys):
    out, summary = a1
    assert set(summary[FIGURES_KEY]) >= {'environment', 'nominal', 'optimal'}
    assert main(['plot', str(out / 'cases.sql'), '--out', str(tmp_path)]) == 0
    assert capsys.readouterr().out.split() == [str(tmp_path / name) for name in PLOTS]
    for name in PLOTS:
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


def test_the_stored_data_is_the_run_s(a1):
    out, summary = a1
    stored = stored_figures(out / 'cases.sql')
    assert stored['nominal_range'] == summary['nominal']['range_m']
    fd = stored['figures']
    assert fd['environment'] == asdict(DEFAULT_ENVIRONMENT)
    assert fd['optimal']['trim'] == 'recorded' and fd['nominal']['trim'] == 'solved'
    thrust = summary['performance']['thrust_N']
    assert fd['optimal']['unknowns']['thrust'] == pytest.approx(thrust, rel=1e-12)
    cav = fd['optimal']['cavity']
    assert cav['offset'].shape == (cav['x'].size, 2) == (cav['radius'].size, 2)


def test_the_cavity_is_in_the_study_s_environment(a1):
    # the environment is the study's, not one guessed back from the recorded sigma
    out, _ = a1
    env = DEFAULT_ENVIRONMENT.updated(depth=5.0)
    fd = figure_data(out / 'cases.sql', env)
    assert fd['environment']['depth'] == 5.0
    nom = fd['nominal']
    sigma = cavitation_number(nom['design']['speed'], env)
    assert nom['cavity']['sigma'] == pytest.approx(sigma, rel=1e-12)
    assert sigma != pytest.approx(cavitation_number(nom['design']['speed'], DEFAULT_ENVIRONMENT))


def test_an_old_study_folder_is_refused_in_one_line(a1, tmp_path, capsys):
    out = tmp_path / 'old'
    shutil.copytree(a1[0], out)
    summary = json.loads((out / 'summary.json').read_text())
    del summary[FIGURES_KEY]  # as an older scmdao wrote it
    (out / 'summary.json').write_text(json.dumps(summary))
    figs = tmp_path / 'figs'
    assert main(['plot', str(out / 'cases.sql'), '--out', str(figs)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'holds no figure data' in err and 're-run' in err
    assert not figs.exists() or not any(figs.iterdir())  # nothing written


def test_figure_data_that_failed_is_reported_by_the_plot(tmp_path):
    fd = figure_data(tmp_path / 'cases.sql')  # no recorder: the study's plots say why
    assert set(fd) == {'error'} and 'FileNotFoundError' in fd['error']
    (tmp_path / 'summary.json').write_text(json.dumps({FIGURES_KEY: fd}))
    with pytest.raises(InputError, match='could not compute its figure data: FileNotFoundError'):
        stored_figures(tmp_path / 'cases.sql')
