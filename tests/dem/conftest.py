"""Fixtures of the engine tests."""

import pytest
from helpers import engine_params

from biaxial.dem.protocols import prepare
from engine_settings import engine


@pytest.fixture(scope="session")
def small_params():
    """Table 1 with 200 discs: a packing prepares in about a second."""
    return engine_params(n_particles=200)


@pytest.fixture(scope="session")
def small_packing(small_params):
    """A prepared (jammed, static, isotropic at p0) packing of 200 discs; do not modify."""
    return prepare(engine(small_params), seed=11)
