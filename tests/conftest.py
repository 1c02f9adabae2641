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
