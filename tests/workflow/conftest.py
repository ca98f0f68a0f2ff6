"""Fixtures of the workflow tests."""

import pytest
from snakemake_runner import TINY, load_config


@pytest.fixture
def tiny_config() -> dict:
    """The tiny campaign's config as a dict (a fresh copy per test)."""
    return load_config(TINY)
