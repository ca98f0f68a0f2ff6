"""Periodic triclinic boxes: conversion to freud and minimum-image separations.

The box is given as in LAMMPS, ``(Lx, Ly, Lz, xy, xz, yz)`` with the tilts as *lengths*, so the
box vectors are a = (Lx, 0, 0), b = (xy, Ly, 0), c = (xz, yz, Lz) (R units). Under shear along x
with gradient y, only xy is non-zero.
"""

from __future__ import annotations

from collections.abc import Sequence

import freud
import numpy as np


def box_matrix(box: Sequence[float]) -> np.ndarray:
    """The 3x3 matrix whose columns are the box vectors a, b, c.

    Raises
    ------
    ValueError
        ``box`` does not have six entries, or a length is non-positive or non-finite.
    """
    values = np.asarray(box, dtype=float)
    if values.shape != (6,):
        shapes = {"box": values.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: box = (Lx, Ly, Lz, xy, xz, yz)")
    lx, ly, lz, xy, xz, yz = values
    if not (np.all(np.isfinite(values)) and min(lx, ly, lz) > 0):
        raise ValueError(f"box={tuple(values.tolist())!r}: finite, positive lengths")
    return np.array([[lx, xy, xz], [0.0, ly, yz], [0.0, 0.0, lz]])


def freud_box(box: Sequence[float]) -> freud.box.Box:
    """A freud box from the LAMMPS box ``(Lx, Ly, Lz, xy, xz, yz)``.

    LAMMPS tilts are lengths; freud's are factors: xy_f = xy / Ly, xz_f = xz / Lz,
    yz_f = yz / Lz, so that the box vectors are a = (Lx, 0, 0), b = (xy, Ly, 0),
    c = (xz, yz, Lz) in both.
    """
    matrix = box_matrix(box)
    lx, ly, lz = np.diag(matrix)
    xy, xz, yz = matrix[0, 1], matrix[0, 2], matrix[1, 2]
    return freud.box.Box(Lx=lx, Ly=ly, Lz=lz, xy=xy / ly, xz=xz / lz, yz=yz / lz)


def minimum_image(delta: np.ndarray, box: Sequence[float]) -> np.ndarray:
    """Minimum-image separation vectors in a periodic triclinic box.

    The fractional coordinates are rounded to the nearest lattice vector, then the 27
    neighbouring images are compared, which gives the true shortest vector for any tilt.

    Parameters
    ----------
    delta
        Shape (M, 3): separations x_j - x_i (R).
    box
        ``(Lx, Ly, Lz, xy, xz, yz)``.

    Returns
    -------
    numpy.ndarray
        Shape (M, 3): the shortest periodic images of ``delta``.
    """
    matrix = box_matrix(box)
    delta = np.asarray(delta, dtype=float).reshape(-1, 3)
    fractional = np.linalg.solve(matrix, delta.T).T
    fractional -= np.round(fractional)
    shifts = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"))
    shifts = shifts.reshape(3, -1).T.astype(float)  # (27, 3)
    candidates = (fractional[:, None, :] + shifts[None, :, :]) @ matrix.T  # (M, 27, 3)
    best = np.argmin(np.einsum("mkd,mkd->mk", candidates, candidates), axis=1)
    return candidates[np.arange(delta.shape[0]), best]
