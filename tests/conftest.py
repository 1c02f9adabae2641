"""Shared fixtures of the physics-core tests."""

import os

os.environ['OPENMDAO_REPORTS'] = '0'

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng():
    """A seeded random generator, so that every run draws the same samples."""
    return np.random.default_rng(20240611)


def pytest_addoption(parser):
    """``--integration``: run the end-to-end tier too (what ``.ci/run`` runs)."""
    parser.addoption(
        '--integration',
        action='store_true',
        help='run the tests marked integration too: whole studies, maps and sweeps, CLI '
        'processes, signals and MPI ranks (.ci/run passes it)',
    )


def _integration_selected(config):
    return config.getoption('--integration') or 'integration' in (
        config.getoption('markexpr') or ''
    )


def pytest_collection_modifyitems(config, items):
    """
    Skip the two tiers that ``pytest -q`` alone leaves out.

    - ``integration``: end-to-end runs, skipped unless ``--integration`` (or ``-m integration``);
      ``.ci/run`` runs them. The fast tier tests the same code on the parts.
    - ``slow``: long checks, skipped unless SCMDAO_SLOW=1; each has a reduced form in the fast or
      the integration tier.
    """
    skip_slow = pytest.mark.skip(
        reason='slow check; run with SCMDAO_SLOW=1 (a reduced form runs in a tier)'
    )
    skip_integration = pytest.mark.skip(reason='end-to-end check; run with --integration')
    slow = os.environ.get('SCMDAO_SLOW') == '1'
    integration = _integration_selected(config)
    for item in items:
        if 'slow' in item.keywords and not slow:
            item.add_marker(skip_slow)
        elif 'integration' in item.keywords and not integration:
            item.add_marker(skip_integration)


@pytest.fixture(scope='session')
def a1_study(tmp_path_factory):
    """
    One complete A1 study (cases/a1_reduced.toml), run once per session as `scmdao run` runs it.

    The tests that only read its outputs share it: ``out`` (summary.json, report.md, cases.sql,
    the plots), ``n2`` (the N2 diagram's folder) and ``summary`` (run_study's return value).
    A test that changes the folder works on a copy of it.
    """
    from types import SimpleNamespace

    from scmdao.problem.case import load_case
    from scmdao.problem.study import run_study

    root = tmp_path_factory.mktemp('a1_study')
    out, n2 = root / 'a1_reduced', root / 'n2'
    summary = run_study(load_case('cases/a1_reduced.toml'), out, quiet=True, n2_dir=n2)
    return SimpleNamespace(out=out, n2=n2, summary=summary)


def pytest_terminal_summary(terminalreporter):
    """One line when the 2-rank MPI tests were skipped for want of the MPI extra."""
    skipped = terminalreporter.stats.get('skipped', [])
    mpi = [r for r in skipped if 'MPI extra not installed' in str(r.longrepr)]
    if mpi:
        terminalreporter.write_line(
            f'{len(mpi)} MPI tests skipped: the MPI extra is not installed '
            '(scripts/install_mpi.sh .venv, seconds)'
        )
