"""Stress drops (plastic events) of a strain-controlled stress series: their count and sizes,
for the quasi-static runs' HDF5 attributes and the benchmarks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.errors import require_positive
from analysis.steady import as_1d


@dataclass(frozen=True)
class StressDrops:
    """Stress drops (plastic events) of a quasi-static stress-strain series.

    Attributes
    ----------
    count : int
        Number of drops.
    mean_size : float
        Mean drop size (units of the stress; NaN when there are none).
    max_size : float
        Largest drop (NaN when there are none).
    sizes : tuple of float
        Drop sizes sigma[i] - sigma[i+1], in the order of the series.
    indices : tuple of int
        Step i of each drop (from sample i to sample i+1).
    min_drop : float
        Threshold used: decreases larger than it are drops.
    """

    count: int
    mean_size: float
    max_size: float
    sizes: tuple[float, ...]
    indices: tuple[int, ...]
    min_drop: float


def stress_drops(sigma: np.ndarray, min_drop: float | None = None) -> StressDrops:
    """Stress drops of a strain-controlled (quasi-static) stress series, one sample per step.

    With the increments d_i = sigma[i+1] - sigma[i], step i is a drop of size -d_i when

        sigma[i] - sigma[i+1] > min_drop.

    Elastic branches raise the stress by about G dgamma per step; ``min_drop`` None uses

        min_drop = 0.1 median{ d_i : d_i > 0 },

    a tenth of the typical elastic loading increment, so that relaxation noise is not counted.
    Consecutive dropping steps count as separate drops (each AQS step relaxes fully).

    Parameters
    ----------
    sigma
        Shape (n,), n >= 2: stress after each strain step (e.g. sigma_xy in E*).
    min_drop
        Threshold in units of ``sigma``, >= 0; None for the default above.

    Returns
    -------
    StressDrops

    Raises
    ------
    ValueError
        Fewer than 2 samples, ``min_drop`` negative or not finite, ``min_drop`` None and no
        positive increment to set it from, or bad ``sigma`` (not one-dimensional, NaN or inf).
    """
    data = as_1d("sigma", sigma)
    if data.size < 2:
        raise ValueError(f"len(sigma)={data.size!r}: need at least 2 samples")
    increments = np.diff(data)
    if min_drop is None:
        rises = increments[increments > 0.0]
        if rises.size == 0:
            raise ValueError(
                "min_drop=None: cannot default: sigma has no positive increment; pass it"
            )
        threshold = 0.1 * float(np.median(rises))
    else:
        threshold = require_positive(min_drop, "min_drop", allow_zero=True)
    where = np.flatnonzero(-increments > threshold)
    sizes = -increments[where]
    return StressDrops(
        count=int(where.size),
        mean_size=float(sizes.mean()) if sizes.size else float("nan"),
        max_size=float(sizes.max()) if sizes.size else float("nan"),
        sizes=tuple(float(s) for s in sizes),
        indices=tuple(int(i) for i in where),
        min_drop=threshold,
    )
