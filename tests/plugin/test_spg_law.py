"""Two particles: force and energy of every law equal the formulas of docs/model.md#elastic-forces.

Each overlap is set up as one pair of unequal spheres along a random direction; LAMMPS's force
on each sphere and the total energy are compared with the numpy reference, evaluated on the
overlap that the stored positions actually give.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import quad
from spg_lammps import energy, evaluate, set_positions, start, state
from spg_reference import ALL_LAWS, C2, C3, EPS1, EPS2, Box, Law, find_contacts, write_data

from analysis.lammps_plugin import open_lammps

RADII = np.array([1.0, 0.7])
RC = RADII[0] * RADII[1] / RADII.sum()
#: Overlaps swept: a decade-spanning range plus points hugging both piecewise joints.
JOINT_OFFSETS = np.array([-1e-6, -1e-9, 0.0, 1e-9, 1e-6])
SWEEP = np.sort(
    np.concatenate([np.geomspace(2e-3, 0.6, 25), EPS1 + JOINT_OFFSETS, EPS2 + JOINT_OFFSETS])
)


class TwoSpheres:
    """A LAMMPS instance holding one pair whose overlap can be set."""

    def __init__(self, folder: Path, law: Law, rng: np.random.Generator) -> None:
        box = Box(np.zeros(3), np.full(3, 20.0))
        x = np.array([[10.0, 10.0, 10.0], [12.0, 10.0, 10.0]])
        self.lmp = open_lammps()
        start(self.lmp, write_data(folder / "pair.data", box, x, RADII), law.pair_style)
        self.rng = rng

    def set_overlap(self, eps: float) -> None:
        """Place the pair at overlap ``eps`` along a random direction, and evaluate."""
        n = self.rng.normal(size=3)
        n /= np.linalg.norm(n)
        r = RADII.sum() - eps * RC
        center = np.array([10.0, 10.0, 10.0])
        set_positions(self.lmp, np.array([center + 0.5 * r * n, center - 0.5 * r * n]))
        evaluate(self.lmp)

    def measure(self) -> tuple[float, NDArray, NDArray, float]:
        """(actual overlap, force on sphere 1, force on sphere 2, energy)."""
        s = state(self.lmp)
        c = find_contacts(s.x, s.radius, s.box)
        assert len(c.eps) == 1
        return float(c.eps[0]), s.f[0], s.f[1], energy(self.lmp)

    def close(self) -> None:
        """Close the LAMMPS instance."""
        self.lmp.close()


@pytest.fixture
def pair_factory(tmp_path: Path, rng: np.random.Generator):
    """Builds :class:`TwoSpheres` for a law; closes them after the test."""
    made: list[TwoSpheres] = []

    def make(law: Law) -> TwoSpheres:
        made.append(TwoSpheres(tmp_path, law, rng))
        return made[-1]

    yield make
    for pair in made:
        pair.close()


def test_reference_prefactors_round_to_published_values() -> None:
    """The continuity prefactors are the published ones (docs/model.md#elastic-forces), rounded
    to four digits."""
    assert round(C2, 2) == 31.62
    assert round(C3, 1) == 790.6
    assert C2 * EPS1**3 == pytest.approx(EPS1**1.5, rel=1e-15)
    assert C3 * EPS2**5 == pytest.approx(C2 * EPS2**3, rel=1e-15)


@pytest.mark.parametrize("law", ALL_LAWS, ids=lambda law: law.pair_style)
def test_reference_energy_is_integral_of_force(law: Law) -> None:
    """The closed-form reference energy is the numerical integral of the reference force."""
    for eps in (0.05, 0.15, 0.35):
        integral, _ = quad(
            lambda h: float(law.force(h / RC, RC)), 0.0, eps * RC,
            points=[EPS1 * RC, EPS2 * RC], epsabs=0.0, epsrel=1e-13, limit=200,
        )
        assert float(law.energy(eps, RC)) == pytest.approx(integral, rel=1e-12)


@pytest.mark.parametrize("law", ALL_LAWS, ids=lambda law: law.pair_style)
def test_force_and_energy_equal_formula(pair_factory, law: Law) -> None:
    """Across the sweep the force vectors and energies agree with docs/model.md to 1e-12."""
    pair = pair_factory(law)
    for target in SWEEP:
        pair.set_overlap(target)
        eps, f1, f2, u = pair.measure()
        s = state(pair.lmp)
        n = (s.x[0] - s.x[1]) / np.linalg.norm(s.x[0] - s.x[1])
        expected = float(law.force(eps, RC)) * n
        assert np.linalg.norm(f1 - expected) <= 1e-12 * np.linalg.norm(expected), target
        np.testing.assert_array_equal(f2, -f1)
        assert u == pytest.approx(float(law.energy(eps, RC)), rel=1e-12, abs=0.0), target


def test_piecewise_prefactors_in_plugin(pair_factory) -> None:
    """Inside the middle and upper pieces the plugin's C are 31.62... and 790.6... ."""
    law = Law("piecewise")
    pair = pair_factory(law)
    measured = {}
    for eps_target, n in ((0.15, 3.0), (0.35, 5.0)):
        pair.set_overlap(eps_target)
        eps, f1, _, _ = pair.measure()
        measured[n] = np.linalg.norm(f1) / (4.0 / 3.0 * RC**2 * eps**n)
    assert round(measured[3.0], 2) == 31.62
    assert round(measured[5.0], 1) == 790.6
    assert measured[3.0] == pytest.approx(EPS1**-1.5, rel=1e-12)
    assert measured[5.0] == pytest.approx(EPS1**-1.5 / EPS2**2, rel=1e-12)


@pytest.mark.parametrize("joint", [EPS1, EPS2])
def test_piecewise_continuous_at_joints(pair_factory, joint: float) -> None:
    """Force and energy have no jump at the joints (to 1e-12 of their values).

    The force just below and just above the joint is extrapolated to the joint with the exponent
    of its own piece; the two limits must coincide. The energy difference across the joint
    must be the work of the force over that tiny interval.
    """
    law = Law("piecewise")
    pair = pair_factory(law)
    n_below, n_above = (1.5, 3.0) if joint == EPS1 else (3.0, 5.0)
    delta = 1e-13
    pair.set_overlap(joint - delta)
    eps_lo, f_lo, _, u_lo = pair.measure()
    pair.set_overlap(joint + delta)
    eps_hi, f_hi, _, u_hi = pair.measure()
    assert eps_lo <= joint < eps_hi
    limit_below = np.linalg.norm(f_lo) * (joint / eps_lo) ** n_below
    limit_above = np.linalg.norm(f_hi) * (joint / eps_hi) ** n_above
    assert limit_above == pytest.approx(limit_below, rel=1e-12)
    # direct: the change across the joint is bounded by the slopes over 2 delta
    slope_bound = (n_below + n_above) * (eps_hi - eps_lo) / joint
    assert abs(np.linalg.norm(f_hi) - np.linalg.norm(f_lo)) <= (slope_bound + 1e-12) * limit_below
    work = limit_below * RC * (eps_hi - eps_lo)
    assert abs(u_hi - u_lo - work) <= 1e-12 * u_lo
