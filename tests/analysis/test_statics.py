"""Contacts, overlaps and moduli of static packings."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

from analysis.errors import TooFewPointsError
from analysis.geometry import minimum_image
from analysis.statics import (
    StretchModulus,
    combine_axes,
    contact_numbers,
    find_contacts,
    mean_overlap,
    modulus_from_shear,
    modulus_from_stretch,
)

# ------------------------------------------------------------------------------------------
# contacts


def test_contact_numbers_complete_graph_with_pendant():
    # ids 10..14 all touch each other (4 contacts each); 15 hangs on 10; 16 touches nobody
    core = list(itertools.combinations(range(10, 15), 2))
    pairs = np.array(core + [(15, 10), (10, 15)])  # duplicate in reverse order counts once
    stats = contact_numbers(pairs, np.arange(10, 17))
    assert stats.n_contacts == 11
    assert stats.Z == pytest.approx(2 * 11 / 7)
    assert stats.n_rattlers == 2
    assert stats.Z_no_rattlers == pytest.approx(4.0)


def test_rattlers_are_removed_recursively():
    # particle 0 has exactly 4 contacts, but three of its partners are rattlers (1 contact)
    # and the fourth is part of a rigid K5 cluster: once the three go, 0 is a rattler too.
    core = list(itertools.combinations(range(4, 9), 2))
    pairs = np.array(core + [(0, 1), (0, 2), (0, 3), (0, 4)])
    stats = contact_numbers(pairs, np.arange(9))
    assert stats.n_rattlers == 4
    assert stats.Z_no_rattlers == pytest.approx(4.0)


def test_all_rattlers_gives_nan():
    stats = contact_numbers(np.array([[1, 2]]), np.array([1, 2, 3]))
    assert stats.n_rattlers == 3 and np.isnan(stats.Z_no_rattlers)
    assert stats.Z == pytest.approx(2 / 3)


@pytest.mark.parametrize(
    ("pairs", "message"),
    [
        (np.array([[1, 99]]), "contacts reference unknown particle ids [99]"),
        (np.array([[2, 2]]), "pairs=[[2, 2]]: a particle cannot touch itself"),
        (np.array([1, 2, 3]), "shapes {'pairs': (3,)} do not satisfy: pairs of shape (M, 2)"),
    ],
)
def test_contact_numbers_bad_input(pairs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        contact_numbers(pairs, np.array([1, 2, 3]))


def test_find_contacts_across_tilted_boundary():
    box = (10.0, 8.0, 6.0, 3.0, 0.0, 0.0)
    radii = np.array([1.0, 1.0, 0.5, 1.0])
    positions = np.array(
        [
            [1.0, 0.2, 3.0],
            [1.0 + 3.0 + 0.5, 0.2 + 8.0 - 1.6, 3.0],  # image of 0 shifted by b, then offset
            [8.0, 4.0, 3.0],
            [8.0, 4.0 + 1.4, 3.0],
        ]
    )
    pairs, eps = find_contacts(positions, radii, box)
    np.testing.assert_array_equal(pairs, [[0, 1], [2, 3]])
    r01 = np.linalg.norm([0.5, -1.6, 0.0])
    expected = [(2.0 - r01) / 0.5, (1.5 - 1.4) / (0.5 / 1.5)]
    np.testing.assert_allclose(eps, expected, rtol=1e-9)
    assert mean_overlap(eps) == pytest.approx(np.mean(expected))
    assert np.isnan(mean_overlap(np.array([])))


def test_minimum_image_is_shortest(rng):
    box = (10.0, 9.0, 8.0, 4.5, -3.0, 2.0)
    delta = rng.uniform(-30, 30, (200, 3))
    short = minimum_image(delta, box)
    lattice = np.array([[10.0, 4.5, -3.0], [0.0, 9.0, 2.0], [0.0, 0.0, 8.0]])
    shifts = np.array(list(itertools.product(range(-8, 9), repeat=3)), dtype=float)
    images = delta[:, None, :] + shifts @ lattice.T
    best = np.linalg.norm(images, axis=2).min(axis=1)
    np.testing.assert_allclose(np.linalg.norm(short, axis=1), best, rtol=1e-12)


# ------------------------------------------------------------------------------------------
# moduli


def stretch_energy(delta, G, volume, b=0.0, u0=-3.0):
    return u0 + 1.5 * G * volume * delta**2 + b * delta**3


@pytest.mark.parametrize("G", [0.01, 0.1, 0.5])
@pytest.mark.parametrize("b", [0.0, 40.0])
def test_modulus_from_stretch_recovers_G(G, b):
    delta = np.array([0.0, 1e-3, 2e-3, 4e-3, 6e-3, 8e-3, 1e-2])
    volume = 4000.0
    result = modulus_from_stretch(delta, stretch_energy(delta, G, volume, b), volume)
    assert result.G == pytest.approx(G, rel=1e-8)
    assert not result.plastic and result.n_points == 6
    assert result.b == pytest.approx(b, rel=1e-6, abs=1e-6)


def test_stretch_detects_drop_and_fits_before_it():
    delta = np.linspace(0, 0.01, 11)
    energy = stretch_energy(delta, 0.1, 1000.0)
    energy[7:] -= 0.5 * (energy[7:] - energy[0])  # a rearrangement releases energy
    result = modulus_from_stretch(delta, energy, 1000.0)
    assert result.plastic and result.n_points == 6
    assert result.delta_max == pytest.approx(0.006)
    assert result.G == pytest.approx(0.1, rel=1e-8)


def test_stretch_detects_sub_quadratic_growth():
    delta = np.linspace(0, 0.01, 11)
    volume = 1000.0
    # grows only linearly beyond delta = 0.005: still increasing but not as delta^2
    du = np.where(delta <= 0.005, 1.5 * 0.1 * volume * delta**2,
                  1.5 * 0.1 * volume * 0.005 * (2 * delta - 0.005) * 0.6)
    result = modulus_from_stretch(delta, du, volume)
    assert result.plastic and result.delta_max <= 0.006


def test_stretch_with_noise_and_both_signs(rng):
    delta = np.array([-6e-3, -4e-3, -2e-3, 0.0, 2e-3, 4e-3, 6e-3])
    volume = 2000.0
    energy = stretch_energy(delta, 0.2, volume, b=50.0)
    energy = energy + rng.normal(0, 1e-5, delta.size) * (delta != 0)
    result = modulus_from_stretch(delta, energy, volume)
    assert abs(result.G - 0.2) < 4 * result.G_stderr + 1e-6


@pytest.mark.parametrize(
    ("delta", "energy", "error", "message"),
    [
        (np.array([1e-3, 2e-3]), np.array([1.0, 2.0]), ValueError,  # no delta = 0
         "delta=[0.001, 0.002]: must include the reference delta = 0"),
        (np.array([0.0, 1e-3]), np.array([1.0, 0.5]), TooFewPointsError,  # drops at once
         "modulus_from_stretch: 0 points for 1 free parameters (need at least 2)"),
        (np.array([0.0, 1e-3]), np.array([1.0]), ValueError,
         "shapes {'delta': (2,), 'energy': (1,)} do not satisfy: delta and energy of shape (k,)"),
    ],
)
def test_stretch_bad_input(delta, energy, error, message):
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        modulus_from_stretch(delta, energy, 100.0)


def _axis(G, plastic=False):
    return StretchModulus(G=G, G_stderr=0.0, a=0.0, b=0.0, n_points=5, delta_max=0.01,
                          plastic=plastic)


@pytest.mark.parametrize(
    ("axes", "G", "spread", "n_plastic"),
    [
        ([_axis(0.10), _axis(0.12), _axis(0.11)], 0.11, 0.02, 0),
        ([_axis(0.10), _axis(0.02, True), _axis(0.12)], 0.11, 0.02, 1),
        ([_axis(0.10, True), _axis(0.02, True), _axis(0.12, True)], 0.10, 0.10, 3),
        ([_axis(np.nan, True), _axis(0.10), _axis(0.12)], 0.11, 0.02, 1),
        ([_axis(np.nan, True), _axis(0.10, True), _axis(0.12, True)], 0.11, 0.02, 3),
        ([_axis(np.nan, True)], np.nan, np.nan, 1),
    ],
)
def test_combine_axes(axes, G, spread, n_plastic):
    combined = combine_axes(axes)
    assert combined.G == pytest.approx(G, nan_ok=True)
    assert combined.spread == pytest.approx(spread, nan_ok=True)
    assert (combined.n_axes, combined.n_plastic) == (len(axes), n_plastic)


def test_combine_axes_empty():
    with pytest.raises(ValueError, match=r"^moduli=\[\]: at least one axis$"):
        combine_axes([])


@pytest.mark.parametrize("G", [0.02, 0.3])
def test_modulus_from_shear(G, rng):
    gamma = np.linspace(0, 0.01, 11)
    sigma = 1e-5 + G * gamma + rng.normal(0, 1e-3 * G * 0.01, gamma.size)
    result = modulus_from_shear(gamma, sigma)
    G_fit, stderr = result
    assert abs(G_fit - G) < 4 * stderr
    assert modulus_from_shear(gamma, sigma, gamma_max=0.005).G == pytest.approx(G, rel=0.05)
    with pytest.raises(TooFewPointsError):
        modulus_from_shear(gamma, sigma, gamma_max=1e-4)
