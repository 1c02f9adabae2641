"""Shared fixtures of the physics-core tests."""

import os

os.environ['OPENMDAO_REPORTS'] = '0'

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng():
    """A seeded random generator, so that every run draws the same samples."""
    return np.random.default_rng(20240611)


def pytest_collection_modifyitems(config, items):
    """Skip the tests marked slow unless SCMDAO_SLOW=1; each has a reduced form that runs."""
    if os.environ.get('SCMDAO_SLOW') == '1':
        return
    skip = pytest.mark.skip(reason='slow check; run with SCMDAO_SLOW=1 (reduced form runs)')
    for item in items:
        if 'slow' in item.keywords:
            item.add_marker(skip)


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
