"""Shared fixtures: LAMMPS instances with the SPG plugin, the repository paths."""

from __future__ import annotations

from pathlib import Path

import pytest

from analysis.lammps_plugin import open_lammps

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def lmp():
    """A fresh serial LAMMPS instance with the plugin loaded; closed afterwards."""
    instance = open_lammps()
    yield instance
    instance.close()
