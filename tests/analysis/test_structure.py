"""Layering detection: disordered versus layered configurations."""

from __future__ import annotations

import re

import numpy as np
import pytest

from analysis.structure import (
    is_ordered,
    layer_structure_factor,
    layering_order,
    steinhardt_q6,
)

N = 1000
THRESHOLD = 0.1  # the paper-scale campaign's ordering.threshold is 0.05, the default's 0.15


def box_for(phi: float, tilt: float = 0.0) -> tuple[float, ...]:
    volume = N * 4.0 / 3.0 * np.pi / phi
    length = volume ** (1 / 3)
    return (length, length, length, tilt * length, 0.0, 0.0)


def random_positions(rng, box):
    frac = rng.random((N, 3))
    matrix = np.array([[box[0], box[3], box[4]], [0, box[1], box[5]], [0, 0, box[2]]])
    return frac @ matrix.T


def layered_positions(rng, box, n_layers, jitter):
    pos = random_positions(rng, box)
    d = box[1] / n_layers
    y = np.floor(pos[:, 1] / d) * d + rng.normal(0.0, jitter, N)
    # moving along y in a tilted box keeps x -> x + xy * dy / Ly
    pos[:, 0] += (y - pos[:, 1]) * box[3] / box[1]
    pos[:, 1] = y
    return pos


@pytest.mark.parametrize("phi", [0.7, 0.8, 0.9])
@pytest.mark.parametrize("tilt", [0.0, 0.4])
def test_random_is_not_ordered(rng, phi, tilt):
    box = box_for(phi, tilt)
    score = layering_order(random_positions(rng, box), box)
    assert score < THRESHOLD / 10
    assert not is_ordered(score, THRESHOLD)


@pytest.mark.parametrize("phi", [0.7, 0.8, 0.9])
@pytest.mark.parametrize("tilt", [0.0, 0.4])
@pytest.mark.parametrize("jitter", [0.0, 0.25])
def test_layered_is_ordered(rng, phi, tilt, jitter):
    box = box_for(phi, tilt)
    n_layers = round(box[1] / 1.7)
    pos = layered_positions(rng, box, n_layers, jitter)
    score = layering_order(pos, box)
    expected = np.exp(-((2 * np.pi * n_layers / box[1]) * jitter) ** 2)
    assert score == pytest.approx(expected, abs=0.05)
    assert is_ordered(score, THRESHOLD)


def test_score_independent_of_periodic_images(rng):
    box = box_for(0.8, 0.3)
    pos = layered_positions(rng, box, round(box[1] / 1.7), 0.2)
    shifted = pos + np.array([box[3], box[1], 0.0]) * rng.integers(-2, 3, (N, 1))
    assert layering_order(shifted, box) == pytest.approx(layering_order(pos, box), rel=1e-9)


def test_spacings_within_window():
    box = box_for(0.8)
    spacing, psi = layer_structure_factor(np.zeros((5, 3)), box, (1.5, 2.0))
    assert np.all((spacing >= 1.5) & (spacing <= 2.0)) and np.allclose(psi, 1.0)


def test_steinhardt_separates_fcc_from_random(rng):
    a, n = 2.6, 6
    cells = np.array(np.meshgrid(*[np.arange(n)] * 3, indexing="ij")).reshape(3, -1).T
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    fcc = ((cells[:, None, :] + basis[None]) * a).reshape(-1, 3)
    box = (n * a, n * a, n * a, 0.0, 0.0, 0.0)
    assert steinhardt_q6(fcc, box) == pytest.approx(0.575, abs=0.01)
    assert steinhardt_q6(random_positions(rng, box_for(0.8)), box_for(0.8)) < 0.3


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: layering_order(np.zeros((3, 2)), box_for(0.8)),
         "shapes {'positions': (3, 2)} do not satisfy: positions of shape (N, 3)"),
        (lambda: layering_order(np.zeros((3, 3)), (1.0, 1.0)),
         "shapes {'box': (2,)} do not satisfy: box = (Lx, Ly, Lz, xy, xz, yz)"),
        (lambda: layering_order(np.zeros((3, 3)), box_for(0.8), (2.0, 1.0)),
         "spacing_range=(2.0, 1.0): 0 < d_min <= d_max"),
        (lambda: layering_order(np.array([[0.0, np.nan, 0.0], [np.inf, 0.0, 0.0]]), box_for(0.8)),
         "positions has 2 non-finite value(s) at indices [1, 3]"),
        (lambda: is_ordered(float("nan"), THRESHOLD), "score=nan: must be finite"),
    ],
)
def test_bad_input(call, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        call()
