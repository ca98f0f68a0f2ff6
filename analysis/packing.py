"""Random close packings of polydisperse spheres, the start of every static and flow run.

Hard spheres are grown to jamming with the event-driven Lubachevsky-Stillinger
algorithm (``spheropack``); the packing is then rescaled so that the mean radius
is R = 1. Compression into the soft, jammed regime happens in LAMMPS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DISTRIBUTIONS = ("uniform", "lognormal", "gaussian")


class PackingError(ValueError):
    """A packing could not be made with the requested parameters."""


@dataclass(frozen=True)
class Packing:
    """Spheres in a periodic cubic box.

    Attributes
    ----------
    positions : ndarray, shape (N, 3)
        Centres in [0, box_length), units of the mean radius R.
    radii : ndarray, shape (N,)
        Radii, mean 1.
    box_length : float
        Edge of the cubic box.
    phi : float
        Volume fraction sum(4/3 pi R_i^3) / box_length^3.
    seed : int
        Seed of the radii and of the growth.
    status : str
        Why the growth stopped (``"jammed"`` on success).
    """

    positions: np.ndarray
    radii: np.ndarray
    box_length: float
    phi: float
    seed: int
    status: str


def sample_radii(n: int, polydispersity: float, distribution: str, seed: int) -> np.ndarray:
    """Radii with mean 1 and standard deviation ``polydispersity``.

    Parameters
    ----------
    n
        Number of particles.
    polydispersity
        Standard deviation / mean of the radii (0.20 in the model).
    distribution
        ``"uniform"`` (default of the campaign: flat on 1 +- sqrt(3) s),
        ``"lognormal"`` or ``"gaussian"`` (truncated at 0.2 and 1.8).
    seed
        Seed of numpy's default generator.

    Returns
    -------
    ndarray, shape (n,)
    """
    if distribution not in DISTRIBUTIONS:
        raise PackingError(f"distribution {distribution!r} not in {DISTRIBUTIONS}")
    if not 0.0 <= polydispersity < 0.5:
        raise PackingError(f"polydispersity {polydispersity} outside [0, 0.5)")
    rng = np.random.default_rng(seed)
    s = polydispersity
    if distribution == "uniform":
        half = np.sqrt(3.0) * s
        radii = rng.uniform(1.0 - half, 1.0 + half, n)
    elif distribution == "lognormal":
        sigma2 = np.log1p(s * s)
        radii = rng.lognormal(-0.5 * sigma2, np.sqrt(sigma2), n)
    else:
        radii = np.empty(0)
        while radii.size < n:
            draw = rng.normal(1.0, s, 2 * n)
            radii = np.concatenate([radii, draw[(draw > 0.2) & (draw < 1.8)]])
        radii = radii[:n]
    return radii / radii.mean()


def jammed_packing(
    n: int,
    polydispersity: float = 0.2,
    distribution: str = "uniform",
    seed: int = 1,
    growth_rate: float = 0.1,
) -> Packing:
    """Grow hard spheres to jamming (Lubachevsky-Stillinger) and rescale to mean radius 1.

    Parameters
    ----------
    n, polydispersity, distribution, seed
        As in :func:`sample_radii`.
    growth_rate
        Dimensionless growth rate of spheropack; faster growth jams at a
        slightly lower phi (about 0.64 at 0.1 for this polydispersity).

    Returns
    -------
    Packing
    """
    import spheropack

    radii = sample_radii(n, polydispersity, distribution, seed)
    result = spheropack.pack(radii=radii, density="max", seed=seed, growth_rate=growth_rate)
    if not result.success:
        raise PackingError(f"Lubachevsky-Stillinger growth failed: status {result.status!r}")
    scale = 1.0 / float(np.mean(result.radii))
    length = float(result.container.lengths[0]) * scale
    positions = np.mod(np.asarray(result.positions) * scale, length)
    r = np.asarray(result.radii) * scale
    phi = float(np.sum(4.0 / 3.0 * np.pi * r**3) / length**3)
    return Packing(positions, r, length, phi, seed, str(result.status))
