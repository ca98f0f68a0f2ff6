"""Steady-state averages of sheared time series and their statistical errors.

A run at constant shear rate gdot is sampled along the strain gamma = gdot t. After a start-up
transient (about 1-2 strain units) the stresses fluctuate around a steady value; the steady part
is the window gamma >= gamma_min (paper: the last 80 of 100 strain units). The samples in the
window are correlated, so the standard error of their mean comes from block averaging.

Block averaging (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)): the series of n samples is
repeatedly halved by averaging neighbouring pairs. At level k (blocks of B = 2^k samples, n_k
blocks with means b_i) the standard error estimate is

    s_k = sqrt( sum_i (b_i - mean)^2 / (n_k (n_k - 1)) ),

which grows with k until the blocks are longer than the correlation time and then levels off.
The block size used is the smallest B satisfying the criterion of Lee, Needs & Towler
(Phys. Rev. B 84, 115119 (2011)), B^3 > 2 n (s_k / s_0)^4, with (s_k/s_0)^2 the estimated
statistical inefficiency; if no level with at least ``min_blocks`` blocks satisfies it, the
largest such level is used and ``SteadyAverage.sem_reliable`` is False (the window is too short
compared to the correlation time for a trustworthy error).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.errors import (
    InvalidValueError,
    MissingColumnsError,
    NonFiniteDataError,
    ShapeMismatchError,
    WindowTooShortError,
)

#: Default minimum number of samples in a steady window.
MIN_SAMPLES = 16
#: Default minimum number of blocks kept by block averaging.
MIN_BLOCKS = 4


@dataclass(frozen=True)
class SteadyAverage:
    """Average of a quantity over the steady window.

    Attributes
    ----------
    mean : float
        Mean of the samples in the window (units of the quantity).
    std : float
        Standard deviation of the samples (ddof=1).
    sem : float
        Standard error of the mean from block averaging.
    n_samples : int
        Samples in the window.
    block_size : int
        Samples per block at the block-averaging level used.
    n_blocks : int
        Blocks at that level.
    sem_reliable : bool
        Whether the block-size criterion was met (False: the window is too short compared to
        the correlation time, and ``sem`` is a lower estimate).
    """

    mean: float
    std: float
    sem: float
    n_samples: int
    block_size: int
    n_blocks: int
    sem_reliable: bool


def _as_1d(name: str, values: object) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1:
        raise ShapeMismatchError({name: array.shape}, f"{name} must be one-dimensional")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise NonFiniteDataError(name, bad)
    return array


def steady_window(strain: np.ndarray, strain_min: float) -> np.ndarray:
    """Mask of the samples in the steady window, ``strain >= strain_min``.

    Parameters
    ----------
    strain
        Shape (n,): accumulated shear strain of each sample (dimensionless).
    strain_min
        Start of the steady window.

    Returns
    -------
    numpy.ndarray
        Shape (n,), bool.

    Raises
    ------
    NonFiniteDataError
        ``strain`` holds NaN or inf.
    InvalidValueError
        ``strain_min`` is not finite.
    """
    strain = _as_1d("strain", strain)
    if not np.isfinite(strain_min):
        raise InvalidValueError("strain_min", strain_min, "must be finite")
    return strain >= strain_min


def block_sem(values: np.ndarray, min_blocks: int = MIN_BLOCKS) -> tuple[float, int, bool]:
    """Standard error of the mean of a correlated series by Flyvbjerg-Petersen blocking.

    Parameters
    ----------
    values
        Shape (n,), n >= 2: the samples, equally spaced in time.
    min_blocks
        Levels with fewer blocks are not considered.

    Returns
    -------
    sem : float
        Standard error of the mean.
    block_size : int
        Samples per block at the level used.
    reliable : bool
        Whether the Lee-Needs-Towler criterion was met at that level.
    """
    data = _as_1d("values", values)
    n = data.size
    if n < 2:
        raise WindowTooShortError(n, 2, float("nan"), float("nan"))
    blocks = data.copy()
    levels: list[tuple[float, int]] = []  # (sem, block size)
    size = 1
    while blocks.size >= max(min_blocks, 2):
        m = blocks.size
        levels.append((float(np.std(blocks, ddof=1) / np.sqrt(m)), size))
        if m % 2:
            blocks = blocks[:-1]
        blocks = 0.5 * (blocks[0::2] + blocks[1::2])
        size *= 2
    if not levels:  # fewer samples than min_blocks: no blocking at all
        return float(np.std(data, ddof=1) / np.sqrt(n)), 1, False
    sem0 = levels[0][0]
    if sem0 == 0.0:
        return 0.0, 1, True
    for sem_k, size_k in levels:
        if size_k**3 > 2.0 * n * (sem_k / sem0) ** 4:
            return sem_k, size_k, True
    sem_k, size_k = levels[-1]
    return sem_k, size_k, False


def steady_average(
    strain: np.ndarray,
    values: np.ndarray,
    strain_min: float,
    min_samples: int = MIN_SAMPLES,
    min_blocks: int = MIN_BLOCKS,
) -> SteadyAverage:
    """Mean, spread and standard error of ``values`` over the window ``strain >= strain_min``.

    Parameters
    ----------
    strain
        Shape (n,): strain of each sample.
    values
        Shape (n,): the quantity (e.g. sigma_xy in E*).
    strain_min
        Start of the steady window.
    min_samples
        Fewest samples accepted in the window.
    min_blocks
        Fewest blocks kept by block averaging (see :func:`block_sem`).

    Returns
    -------
    SteadyAverage

    Raises
    ------
    WindowTooShortError
        Fewer than ``min_samples`` (and at least 2) samples in the window.
    ShapeMismatchError, NonFiniteDataError
        Bad input arrays.
    """
    strain = _as_1d("strain", strain)
    values = _as_1d("values", values)
    if strain.shape != values.shape:
        raise ShapeMismatchError(
            {"strain": strain.shape, "values": values.shape}, "strain and values of equal shape"
        )
    mask = steady_window(strain, strain_min)
    n = int(mask.sum())
    required = max(int(min_samples), 2)
    if n < required:
        strain_max = float(strain.max()) if strain.size else float("nan")
        raise WindowTooShortError(n, required, float(strain_min), strain_max)
    window = values[mask]
    sem, block_size, reliable = block_sem(window, min_blocks=min_blocks)
    return SteadyAverage(
        mean=float(window.mean()),
        std=float(window.std(ddof=1)),
        sem=sem,
        n_samples=n,
        block_size=block_size,
        n_blocks=n // block_size,
        sem_reliable=reliable,
    )


#: Stress columns needed by :func:`steady_stresses`.
STRESS_COLUMNS = ("strain", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy")


def steady_stresses(
    frame: pd.DataFrame,
    strain_min: float,
    min_samples: int = MIN_SAMPLES,
    extra: Mapping[str, str] | None = None,
) -> dict[str, float]:
    """Steady shear stress and normal stress differences of one run.

    With the stress tensor sigma (the stress, sigma = -P_virial, in E*):

        sigma = sigma_xy,   N1 = sigma_xx - sigma_yy,   N2 = sigma_yy - sigma_zz,

    each computed sample by sample and then averaged over ``strain >= strain_min``.

    Parameters
    ----------
    frame
        A run's time series (:func:`analysis.io.read_timeseries`) with columns ``strain``,
        ``sigma_xx``, ``sigma_yy``, ``sigma_zz``, ``sigma_xy``.
    strain_min
        Start of the steady window.
    min_samples
        Fewest samples accepted in the window.
    extra
        Further columns to average, output name -> column (e.g. ``{"Z": "Z"}``).

    Returns
    -------
    dict
        ``sigma``, ``N1``, ``N2`` and each extra name, each with ``_std`` and ``_sem``
        companions; ``n_samples``; ``strain_total`` (largest strain reached); ``sem_reliable``
        (1.0 if every block-averaging criterion was met, else 0.0).

    Raises
    ------
    MissingColumnsError
        A needed column is absent.
    WindowTooShortError
        Too few samples in the window.
    """
    extra = dict(extra or {})
    missing = [c for c in (*STRESS_COLUMNS, *extra.values()) if c not in frame.columns]
    if missing:
        raise MissingColumnsError(missing, "time series")
    strain = frame["strain"].to_numpy(dtype=float)
    series = {
        "sigma": frame["sigma_xy"].to_numpy(dtype=float),
        "N1": (frame["sigma_xx"] - frame["sigma_yy"]).to_numpy(dtype=float),
        "N2": (frame["sigma_yy"] - frame["sigma_zz"]).to_numpy(dtype=float),
    }
    for name, column in extra.items():
        series[name] = frame[column].to_numpy(dtype=float)
    out: dict[str, float] = {}
    reliable = True
    n_samples = 0
    for name, values in series.items():
        avg = steady_average(strain, values, strain_min, min_samples=min_samples)
        out[name] = avg.mean
        out[f"{name}_std"] = avg.std
        out[f"{name}_sem"] = avg.sem
        reliable = reliable and avg.sem_reliable
        n_samples = avg.n_samples
    out["n_samples"] = float(n_samples)
    out["strain_total"] = float(strain.max())
    out["sem_reliable"] = 1.0 if reliable else 0.0
    return out
