"""Fixtures of the plugin tests: relaxed polydisperse packings, built once per session."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import start, state
from spg_reference import Box, random_configuration, write_data

from analysis.lammps_plugin import open_lammps


@dataclass(frozen=True)
class Packing:
    """A relaxed configuration and the data file that holds it.

    Attributes
    ----------
    box
        The periodic box.
    x
        Positions, shape (N, 3), inside the box.
    radius
        Radii, shape (N,).
    datafile
        LAMMPS data file (atom_style sphere) of this configuration.
    """

    box: Box
    x: NDArray
    radius: NDArray
    datafile: Path

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.x)


class PackingFactory:
    """Builds and caches relaxed Hertz packings (random positions, then conjugate gradient)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.cache: dict[tuple, Packing] = {}

    def __call__(
        self,
        n: int,
        phi: float = 0.8,
        seed: int = 1,
        tilts: tuple[float, float, float] = (0.0, 0.0, 0.0),
        maxiter: int = 2000,
    ) -> Packing:
        """A packing of ``n`` spheres at volume fraction ``phi`` relaxed with Hertz contacts.

        Parameters
        ----------
        n, phi, seed, tilts
            As in :func:`spg_reference.random_configuration`.
        maxiter
            Conjugate-gradient iterations (force tolerance 1e-12 in reduced units).
        """
        key = (n, phi, seed, tilts, maxiter)
        if key not in self.cache:
            box, x, radius = random_configuration(n, phi, seed, tilts)
            raw = write_data(self.folder / f"random_{len(self.cache)}.data", box, x, radius)
            lmp = open_lammps()
            try:
                start(lmp, raw, "power 1.5")
                lmp.commands_string(f"min_style cg\nminimize 0 1e-12 {maxiter} {10 * maxiter}")
                s = state(lmp)
            finally:
                lmp.close()
            path = write_data(self.folder / f"packing_{len(self.cache)}.data", s.box, s.x, s.radius)
            self.cache[key] = Packing(s.box, s.x, s.radius, path)
        return self.cache[key]


@pytest.fixture(scope="session")
def packing(tmp_path_factory: pytest.TempPathFactory) -> PackingFactory:
    """Factory of relaxed packings, shared by all tests of the session."""
    return PackingFactory(tmp_path_factory.mktemp("packings"))


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded random generator, the same in every test."""
    return np.random.default_rng(20261214)
