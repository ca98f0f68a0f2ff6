"""Fixtures of the analysis tests: a seeded generator and a small synthetic campaign."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from synthetic_campaign import make_flow, make_statics


@pytest.fixture
def rng() -> np.random.Generator:
    """A generator with a fixed seed, so that every test sees the same synthetic data."""
    return np.random.default_rng(20240611)


@pytest.fixture(scope="session")
def statics() -> pd.DataFrame:
    """statics.csv of the synthetic campaign; shared, do not modify."""
    return make_statics()


@pytest.fixture(scope="session")
def flow() -> pd.DataFrame:
    """flow.csv of the synthetic campaign; shared, do not modify."""
    return make_flow()
