"""Near-field drag of one pair with prescribed velocities: EHD lubrication and sliding friction.

docs/model.md#near-field-drag: f_EHD = -(eta_s C |u_par| E* Rc^3)^(1/2) eps^((2n+1)/4) t and
f_C = -mu f_elas t, t = u_par / |u_par|, acting equally and oppositely on both spheres, zero when
u_par = 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import State, evaluate, set_positions, set_velocities, start, state
from spg_reference import HERTZ, Box, Law, find_contacts, pair_forces, write_data

from analysis.lammps_plugin import open_lammps

RADII = np.array([1.1, 0.8])
RC = RADII[0] * RADII[1] / RADII.sum()
CENTER = np.array([10.0, 10.0, 10.0])

NEAR_MODELS = {
    "ehd": "ehd yes",
    "coulomb": "mu 0.3",
    "both": "ehd yes mu 0.1 eta 2.0 estar 1.7",
}


def near_kwargs(settings: str) -> dict:
    """The keyword arguments of :func:`spg_reference.pair_forces` for pair_style keywords."""
    words = settings.split()
    pairs = dict(zip(words[::2], words[1::2], strict=True))
    return {
        "ehd": pairs.get("ehd") == "yes",
        "mu": float(pairs.get("mu", 0.0)),
        "eta": float(pairs.get("eta", 1.0)),
        "estar": float(pairs.get("estar", 1.0)),
    }


class MovingPair:
    """Two overlapping spheres with velocities set by the test."""

    def __init__(self, folder: Path, law: Law, settings: str) -> None:
        box = Box(np.zeros(3), np.full(3, 20.0))
        x = np.array([CENTER, CENTER + np.array([1.8, 0.0, 0.0])])
        self.lmp = open_lammps()
        start(self.lmp, write_data(folder / "pair.data", box, x, RADII),
              f"{law.pair_style} {settings}")

    def forces(self, eps: float, n: NDArray, v: NDArray) -> tuple[NDArray, NDArray, State]:
        """Forces on both spheres at overlap ``eps`` along unit vector ``n`` (1 minus 2)."""
        r = RADII.sum() - eps * RC
        set_positions(self.lmp, np.array([CENTER + 0.5 * r * n, CENTER - 0.5 * r * n]))
        set_velocities(self.lmp, v)
        evaluate(self.lmp)
        s = state(self.lmp)
        return s.f[0], s.f[1], s


@pytest.fixture
def moving_pair(tmp_path: Path):
    """Factory of :class:`MovingPair`; closes them after the test."""
    made: list[MovingPair] = []

    def make(law: Law, settings: str) -> MovingPair:
        made.append(MovingPair(tmp_path, law, settings))
        return made[-1]

    yield make
    for pair in made:
        pair.lmp.close()


def unit(rng: np.random.Generator) -> NDArray:
    """A random unit vector."""
    n = rng.normal(size=3)
    return n / np.linalg.norm(n)


@pytest.mark.parametrize("model", NEAR_MODELS)
@pytest.mark.parametrize(
    ("law", "eps"),
    [(HERTZ, 0.08), (Law("power", 2.5), 0.2), (Law("power", 5.0), 0.3),
     (Law("piecewise"), 0.05), (Law("piecewise"), 0.15), (Law("piecewise"), 0.3)],
    ids=lambda p: p.pair_style if isinstance(p, Law) else str(p),
)
def test_drag_equals_formula(moving_pair, rng, law: Law, eps: float, model: str) -> None:
    """Random velocities: the force equals the formula to 1e-12 and is equal and opposite."""
    pair = moving_pair(law, NEAR_MODELS[model])
    kwargs = near_kwargs(NEAR_MODELS[model])
    for _ in range(5):
        v = rng.normal(scale=0.05, size=(2, 3))
        f1, f2, s = pair.forces(eps, unit(rng), v)
        c = find_contacts(s.x, s.radius, s.box)
        expected = pair_forces(c, law, v, **kwargs)[0]
        elastic = pair_forces(c, law, estar=kwargs["estar"])[0]
        assert np.linalg.norm(expected - elastic) > 1e-3 * np.linalg.norm(elastic)
        assert np.linalg.norm(f1 - expected) <= 1e-12 * np.linalg.norm(expected)
        np.testing.assert_array_equal(f2, -f1)
        # the drag opposes the tangential relative velocity
        uab = v[0] - v[1]
        n = c.normal[0]
        upar = uab - (uab @ n) * n
        drag = f1 - elastic
        assert drag @ upar == pytest.approx(-np.linalg.norm(drag) * np.linalg.norm(upar),
                                            rel=1e-10)


@pytest.mark.parametrize("model", NEAR_MODELS)
@pytest.mark.parametrize("law", [HERTZ, Law("piecewise")], ids=lambda law: law.pair_style)
def test_no_drag_without_tangential_velocity(moving_pair, rng, law: Law, model: str) -> None:
    """A purely normal relative velocity, or a common translation, gives the elastic force only.

    The normal directions are random, so the tangential part of the relative velocity is
    zero only up to rounding; the force must still be exactly central (no friction along a
    direction that is rounding noise).
    """
    pair = moving_pair(law, NEAR_MODELS[model])
    estar = near_kwargs(NEAR_MODELS[model])["estar"]
    for eps in (0.05, 0.15, 0.3):
        n = unit(rng)
        common = rng.normal(scale=0.05, size=3)
        for v in (
            np.array([common + 0.03 * n, common - 0.01 * n]),  # approaching along n
            np.array([common - 0.02 * n, common + 0.02 * n]),  # separating along n
            np.array([common, common]),  # moving together
        ):
            f1, f2, s = pair.forces(eps, n, v)
            c = find_contacts(s.x, s.radius, s.box)
            elastic = pair_forces(c, law, estar=estar)[0]
            assert np.linalg.norm(f1 - elastic) <= 1e-12 * np.linalg.norm(elastic)
            np.testing.assert_array_equal(f2, -f1)


@pytest.mark.parametrize("model", NEAR_MODELS)
def test_drag_is_galilean_invariant(moving_pair, rng, model: str) -> None:
    """Adding the same velocity to both spheres leaves the force unchanged."""
    pair = moving_pair(HERTZ, NEAR_MODELS[model])
    n = unit(rng)
    v = rng.normal(scale=0.05, size=(2, 3))
    f_ref, _, _ = pair.forces(0.1, n, v)
    f_moved, _, _ = pair.forces(0.1, n, v + rng.normal(scale=1.0, size=3))
    assert np.linalg.norm(f_moved - f_ref) <= 1e-12 * np.linalg.norm(f_ref)


def test_slow_sliding_has_full_friction(moving_pair, rng) -> None:
    """Sliding a millionth as fast as the normal approach still gives the whole mu f_elas.

    Only rounding-level tangential velocities count as no sliding.
    """
    law = HERTZ
    pair = moving_pair(law, NEAR_MODELS["coulomb"])
    n = unit(rng)
    t = np.cross(n, unit(rng))
    t /= np.linalg.norm(t)
    v = np.array([0.03 * n + 3e-8 * t, np.zeros(3)])
    f1, _, s = pair.forces(0.1, n, v)
    c = find_contacts(s.x, s.radius, s.box)
    elastic = pair_forces(c, law)[0]
    drag = f1 - elastic
    assert np.linalg.norm(drag) == pytest.approx(0.3 * np.linalg.norm(elastic), rel=1e-12)
    assert drag @ t == pytest.approx(-np.linalg.norm(drag), rel=1e-8)
