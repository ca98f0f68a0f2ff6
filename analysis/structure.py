"""Detection of shear-induced order: layers in the flow-vorticity plane.

At high shear rates and low moduli, sheared glasses can organise into layers parallel to the
flow-vorticity (x-z) plane, stacked along the gradient direction y. Such runs are flagged and
kept out of the flow-curve fits.

Layering order parameter
    For wave vectors normal to the x-z face of the box, k_n = 2 pi n b2 (b2 the reciprocal box
    vector with b2 . a = b2 . c = 0, b2 . b = 1; for yz = 0 this is k_n = (0, 2 pi n / Ly, 0)
    whatever xy and xz, so these wave vectors are allowed in the sheared box), the structure
    factor is

        S(k_n) = |sum_j exp(i k_n . r_j)|^2 / N.

    The order parameter is the normalised maximum over n in a window of layer spacings
    d_n = 1 / |n b2| around the first peak of the pair structure (default
    d in [1.4, 2.1] R, i.e. 0.7-1.05 particle diameters; close-packed layers at
    phi = 0.7-0.9 are 1.5-1.75 R apart):

        psi = max_n S(k_n) / N  in [0, 1].

    psi = 1 for particles exactly on planes d apart and psi = exp(-k^2 <u^2>) for Gaussian
    displacements u about them. For a disordered configuration S(k) is of order S(k_peak)
    ~ 1-3 (exponentially distributed for a single wave vector), so psi ~ 3 / N.

Threshold
    The config key ``ordering.threshold`` (the schema holds its default). 0.1 is about 30
    times the disordered baseline at N = 1000 (false-alarm probability below 1e-10 there,
    below 1e-4 at N = 300), and reached by layers with rms displacements up to about 0.4 R at
    spacing 1.7 R; use larger N or a larger threshold for N < 300.

A second, complementary measure is the averaged Steinhardt bond order q6 (Lechner & Dellago),
from freud: 0.57 for FCC, about 0.1 for uncorrelated points; disordered dense packings lie in
between, well below the crystalline values.
"""

from __future__ import annotations

from collections.abc import Sequence

import freud
import numpy as np

from analysis.errors import require_finite
from analysis.geometry import box_matrix, freud_box

#: Default window of layer spacings searched (R units).
SPACING_RANGE: tuple[float, float] = (1.4, 2.1)


def _positions(positions: np.ndarray) -> np.ndarray:
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] == 0:
        shapes = {"positions": positions.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: positions of shape (N, 3)")
    require_finite(positions, "positions")
    return positions


def layer_structure_factor(
    positions: np.ndarray,
    box: Sequence[float],
    spacing_range: tuple[float, float] = SPACING_RANGE,
) -> tuple[np.ndarray, np.ndarray]:
    """S(k_n) / N for the wave vectors normal to the x-z face within a spacing window.

    Parameters
    ----------
    positions
        Shape (N, 3), R units (need not be wrapped into the box).
    box
        ``(Lx, Ly, Lz, xy, xz, yz)`` with LAMMPS tilt lengths.
    spacing_range
        (d_min, d_max): layer spacings searched (R). Every integer n with d_n in the window is
        used; if there is none, the n whose d_n is closest to the window's middle.

    Returns
    -------
    spacing : numpy.ndarray
        Shape (K,): layer spacings d_n = 1 / |n b2| (R).
    psi : numpy.ndarray
        Shape (K,): S(k_n) / N = |mean_j exp(i k_n . r_j)|^2.
    """
    positions = _positions(positions)
    d_min, d_max = (float(v) for v in spacing_range)
    if not 0 < d_min <= d_max:
        raise ValueError(f"spacing_range={spacing_range!r}: 0 < d_min <= d_max")
    b2 = np.linalg.inv(box_matrix(box))[1]  # b2 . a = b2 . c = 0, b2 . b = 1
    period = 1.0 / np.linalg.norm(b2)  # distance between lattice planes spanned by a and c
    n_values = np.arange(int(np.ceil(period / d_max)), int(np.floor(period / d_min)) + 1)
    n_values = n_values[n_values >= 1]
    if n_values.size == 0:
        n_values = np.array([max(1, round(period / (0.5 * (d_min + d_max))))])
    phase = 2.0 * np.pi * np.outer(n_values, positions @ b2)  # (K, N)
    amplitude = np.exp(1j * phase).mean(axis=1)
    return period / n_values, np.abs(amplitude) ** 2


def layering_order(
    positions: np.ndarray,
    box: Sequence[float],
    spacing_range: tuple[float, float] = SPACING_RANGE,
) -> float:
    """Layering order parameter psi = max_n S(k_n) / N (see the module docstring).

    Parameters
    ----------
    positions
        Shape (N, 3), R units.
    box
        ``(Lx, Ly, Lz, xy, xz, yz)`` with LAMMPS tilt lengths.
    spacing_range
        Window of layer spacings searched (R).

    Returns
    -------
    float
        psi in [0, 1]: ~ 3/N for disordered packings, -> 1 for perfect layers.
    """
    return float(layer_structure_factor(positions, box, spacing_range)[1].max())


def is_ordered(score: float, threshold: float) -> bool:
    """Whether a layering score exceeds the threshold (config key ``ordering.threshold``).

    Raises
    ------
    ValueError
        ``score`` is NaN.
    """
    require_finite(score, "score")
    return bool(score > threshold)


def steinhardt_q6(
    positions: np.ndarray,
    box: Sequence[float],
    num_neighbors: int = 12,
    average: bool = True,
) -> float:
    """Mean Steinhardt bond-orientational order q6 over particles (freud).

    Parameters
    ----------
    positions
        Shape (N, 3), R units; N > ``num_neighbors``.
    box
        ``(Lx, Ly, Lz, xy, xz, yz)``.
    num_neighbors
        Nearest neighbours defining the bonds.
    average
        Use the Lechner-Dellago average over the first shell (sharper distinction between
        disordered and crystalline environments; FCC gives 0.57).

    Returns
    -------
    float
        The mean of q6 over particles.
    """
    positions = _positions(positions)
    if positions.shape[0] <= num_neighbors:
        raise ValueError(
            f"num_neighbors={num_neighbors!r}: needs more than that many particles "
            f"(got {positions.shape[0]})"
        )
    fbox = freud_box(box)
    points = fbox.wrap(positions.astype(np.float32))
    order = freud.order.Steinhardt(6, average=average)
    order.compute((fbox, points), neighbors={"num_neighbors": int(num_neighbors),
                                             "exclude_ii": True})
    return float(np.mean(order.particle_order))
