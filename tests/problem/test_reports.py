"""``scmdao run --reports``: OpenMDAO's reports in the run's folder, and none without it."""

from pathlib import Path

import pytest

from scmdao.cli import main

A1 = Path('cases/a1_reduced.toml')


@pytest.fixture
def short_a1(tmp_path):
    """A1 cut to three SLSQP iterations: enough for the reports, a few seconds to run."""
    text = A1.read_text().replace('maxiter = 200', 'maxiter = 3')
    assert 'maxiter = 3' in text
    path = tmp_path / 'a1_short.toml'
    path.write_text(text)
    return path


def _run(case, out, *more):
    n2 = out.parent / f'{out.name}_n2'
    main(['run', str(case), '--out', str(out), '--quiet', '--n2-dir', str(n2), *more])
    assert (out / 'summary.json').is_file()


@pytest.mark.integration
def test_reports_are_written_into_the_run_folder(short_a1, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / 'with'
    _run(short_a1, out, '--reports')
    reports = out / 'a1_reduced_out' / 'reports'  # <problem name>_out: the case's name
    for report in ('n2.html', 'driver_scaling_report.html', 'opt_report.html', 'inputs.html'):
        assert (reports / report).is_file(), report
    # nothing of OpenMDAO's outside the run's folder
    assert not list(tmp_path.glob('*_out'))


@pytest.mark.integration
def test_no_reports_without_the_flag(short_a1, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / 'without'
    _run(short_a1, out)
    assert not list(out.rglob('reports'))
    assert not list(tmp_path.rglob('n2.html'))
