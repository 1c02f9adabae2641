"""Shared fixtures of the physics-core tests."""

import os

os.environ['OPENMDAO_REPORTS'] = '0'

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng():
    """A seeded random generator, so that every run draws the same samples."""
    return np.random.default_rng(20240611)
