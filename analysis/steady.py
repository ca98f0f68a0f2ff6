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

Stop rule
---------
:func:`steady_state` decides, from the time series written so far, whether a sheared run may stop:
it is *converged* when the standard error of the steady mean is below a requested fraction
``precision`` of the mean, the steady window is at least ``strain_steady_min`` strain units long,
and the two halves of the window agree (no drift, :data:`DRIFT_Z_MAX`); it *stops* when converged
or when the run has reached ``strain_max``. The decision is a pure function of the arrays, so a
resumed run decides exactly as an uninterrupted one.

Errors there come from the statistical inefficiency g (:func:`statistical_inefficiency`, the
integrated autocorrelation time of Chodera et al., J. Chem. Theory Comput. 3, 26 (2007), as
``pymbar.timeseries.statistical_inefficiency`` computes it): sem = sqrt(g var / n).

The start-up transient is detected (:func:`detect_transient`) by Chodera's criterion (J. Chem.
Theory Comput. 12, 1799 (2016), ``pymbar.timeseries.detect_equilibration``): the window start t0
maximises the number of effectively uncorrelated samples (n - t0) / g(t0). It is written here
rather than imported because pymbar 4 prints banners at import (a timeseries caveat and a missing
JAX notice) and pulls in numexpr, and because it evaluates g at every start (O(n^2) or worse);
here t0 is searched on a coarse grid refined around its best points, O(n log n) for a fixed grid
size, and at most half of the series (:data:`MAX_TRANSIENT_FRACTION`) may be transient, so a
drifting series keeps a long window and fails the drift test instead of shrinking to its tail.
On synthetic start-ups the result is within a few samples of pymbar 4.0.3's exhaustive scan.
Chodera's criterion was preferred to MSER-5 because it uses the same g as the error bar, so the
window and its error are consistent.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from analysis.errors import require_finite

if TYPE_CHECKING:  # pandas is not imported at run time: the LAMMPS jobs start faster without it
    import pandas as pd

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
        shapes = {name: array.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: {name} must be one-dimensional")
    require_finite(array, name)
    return array


def _series(strain: object, values: object) -> tuple[np.ndarray, np.ndarray]:
    """``strain`` and ``values`` as one-dimensional, finite arrays of equal shape."""
    strain = _as_1d("strain", strain)
    values = _as_1d("values", values)
    if strain.shape != values.shape:
        shapes = {"strain": strain.shape, "values": values.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: strain and values of equal shape")
    return strain, values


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
    ValueError
        ``strain`` holds NaN or inf, or ``strain_min`` is not finite.
    """
    strain = _as_1d("strain", strain)
    require_finite(strain_min, "strain_min")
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

    Raises
    ------
    ValueError
        Fewer than 2 samples, or ``values`` not one-dimensional or holding NaN or inf.
    """
    data = _as_1d("values", values)
    n = data.size
    if n < 2:
        raise ValueError(f"len(values)={n!r}: need at least 2 samples")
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
    ValueError
        Fewer than ``min_samples`` (and at least 2) samples in the window, or bad input
        arrays (shapes, NaN or inf).
    """
    strain, values = _series(strain, values)
    mask = steady_window(strain, strain_min)
    n = int(mask.sum())
    required = max(int(min_samples), 2)
    if n < required:
        strain_max = float(strain.max()) if strain.size else float("nan")
        raise ValueError(
            f"steady window strain >= {float(strain_min)} holds {n} samples "
            f"(need {required}); the series ends at strain {strain_max}"
        )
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
    KeyError
        A needed column is absent.
    ValueError
        Too few samples in the window.
    """
    extra = dict(extra or {})
    missing = [c for c in (*STRESS_COLUMNS, *extra.values()) if c not in frame.columns]
    if missing:
        raise KeyError(f"time series lacks column(s) {missing}")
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


# --------------------------------------------------------------------------------------------
# Stop rule: statistical inefficiency, start-up transient, convergence of a running series
# --------------------------------------------------------------------------------------------

#: Lags t <= MIN_LAG are always summed into g, even where C(t) <= 0 (pymbar's ``mintime``).
MIN_LAG = 3
#: Candidate window starts on the coarse grid of :func:`detect_transient` (and again on its
#: refinement).
N_CANDIDATES = 64
#: Best coarse candidates around which :func:`detect_transient` refines its grid.
N_REFINED = 3
#: The transient may take at most this fraction of the series (the steady window is at least
#: the rest).
MAX_TRANSIENT_FRACTION = 0.5
#: Fewest samples that :func:`steady_state` analyses (in the series and in the window).
MIN_STOP_SAMPLES = 16
#: Largest accepted |drift_z|, the difference of the two half-window means in standard errors.
DRIFT_Z_MAX = 3.0
#: Relative tolerance on ``strain_max`` (float strain counters rarely hit it exactly).
STRAIN_MAX_RTOL = 1e-9


def _inefficiency(data: np.ndarray) -> float:
    """Statistical inefficiency of a validated 1-d array with at least 2 samples."""
    n = data.size
    dx = data - data.mean()
    nfft = 1 << (2 * n - 1).bit_length()  # zero-padded to >= 2n: no circular wrap-around
    spectrum = np.fft.rfft(dx, nfft)
    acov = np.fft.irfft(spectrum.real**2 + spectrum.imag**2, nfft)[:n]  # sum_i dx_i dx_{i+t}
    if acov[0] <= 0.0:  # constant series: no fluctuations, no correlation
        return 1.0
    lags = np.arange(1, n - 1)
    if lags.size == 0:
        return 1.0
    corr = acov[1 : n - 1] / (n - lags) / (acov[0] / n)
    stop = np.flatnonzero((corr <= 0.0) & (lags > MIN_LAG))
    end = stop[0] if stop.size else lags.size
    g = 1.0 + 2.0 * float(np.sum(corr[:end] * (1.0 - lags[:end] / n)))
    return max(g, 1.0)


def statistical_inefficiency(values: np.ndarray) -> float:
    """Statistical inefficiency g >= 1 of a correlated series of equally spaced samples.

    With dx_i = x_i - mean(x), the normalised autocorrelation function

        C(t) = [ sum_{i=0}^{n-t-1} dx_i dx_{i+t} / (n - t) ] / [ sum_i dx_i^2 / n ],

    and

        g = 1 + 2 sum_{t=1}^{t_c - 1} (1 - t/n) C(t),

    where t_c is the first lag t > :data:`MIN_LAG` with C(t) <= 0 (the sum is cut there because
    the tail of C is noise). This is ``pymbar.timeseries.statistical_inefficiency`` (the exact
    sums, computed by FFT in O(n log n)). The variance of the mean of n samples is g var / n;
    g is the integrated autocorrelation time 1 + 2 sum C(t) in units of the sample spacing
    (g = (1 + rho) / (1 - rho) for an AR(1) series of lag-1 correlation rho). A constant series
    has g = 1.

    Parameters
    ----------
    values
        Shape (n,), n >= 2: the samples, equally spaced in time or strain.

    Returns
    -------
    float
        g, dimensionless (in samples), at least 1.

    Raises
    ------
    ValueError
        Fewer than 2 samples, or ``values`` not one-dimensional or holding NaN or inf.
    """
    data = _as_1d("values", values)
    if data.size < 2:
        raise ValueError(f"len(values)={data.size!r}: need at least 2 samples")
    return _inefficiency(data)


def _effective_samples(data: np.ndarray, t0: int) -> float:
    tail = data[t0:]
    return tail.size / _inefficiency(tail)


def detect_transient(
    values: np.ndarray,
    *,
    n_candidates: int = N_CANDIDATES,
    max_fraction: float = MAX_TRANSIENT_FRACTION,
) -> int:
    """Index where the start-up transient of a series ends (Chodera's equilibration criterion).

    The window start is

        t0 = argmax_{t} (n - t) / g(x[t:]),

    the start that keeps the most effectively uncorrelated samples, with g from
    :func:`statistical_inefficiency` (``pymbar.timeseries.detect_equilibration``; J. Chem.
    Theory Comput. 12, 1799 (2016)). Including a transient inflates both the variance and the
    correlation of the window, so n/g drops; cutting into the steady part loses samples. The
    candidates t are ``n_candidates`` evenly spaced integers in [0, max_fraction (n - 1)], then
    as many again between the neighbours of each of the :data:`N_REFINED` best (every integer
    when they are closer); ties go to the earliest t. Cost: at most (1 + N_REFINED)
    ``n_candidates`` evaluations of g, O(n log n) each.
    The result depends on the array only (deterministic).

    Parameters
    ----------
    values
        Shape (n,), n >= 2: the samples, equally spaced.
    n_candidates
        Points of the coarse grid (at least 2).
    max_fraction
        Largest fraction of the series counted as transient, in (0, 1).

    Returns
    -------
    int
        t0, the index of the first sample of the steady window (0 <= t0 <= max_fraction (n-1)).

    Raises
    ------
    ValueError
        Fewer than 2 samples, ``n_candidates`` < 2, ``max_fraction`` not in (0, 1), or bad
        ``values`` (not one-dimensional, NaN or inf).
    """
    data = _as_1d("values", values)
    n = data.size
    if n < 2:
        raise ValueError(f"len(values)={n!r}: need at least 2 samples")
    if int(n_candidates) != n_candidates or n_candidates < 2:
        raise ValueError(f"n_candidates={n_candidates!r}: must be an integer >= 2")
    if not 0.0 < max_fraction < 1.0:
        raise ValueError(f"max_fraction={max_fraction!r}: must lie in (0, 1)")
    t_last = min(int(np.floor(max_fraction * (n - 1))), n - 2)  # keep at least 2 samples
    if t_last <= 0:
        return 0
    grid = [int(t) for t in np.unique(np.round(np.linspace(0, t_last, int(n_candidates))))]
    scores = {t: _effective_samples(data, t) for t in grid}
    ranked = sorted(grid, key=lambda t: (-scores[t], t))
    for best in ranked[:N_REFINED]:
        k = grid.index(best)
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        for t in np.unique(np.round(np.linspace(lo, hi, min(int(n_candidates), hi - lo + 1)))):
            if int(t) not in scores:
                scores[int(t)] = _effective_samples(data, int(t))
    return min(scores, key=lambda t: (-scores[t], t))


@dataclass(frozen=True)
class SteadyState:
    """Steady state of a running sheared series and the stop decision.

    Attributes
    ----------
    strain_transient : float
        Strain of the first sample of the steady window (NaN if the series is too short).
    strain_steady : float
        Length of the steady window in strain, last minus first sample strain (NaN if too
        short).
    mean : float
        Mean of the window (units of the quantity; NaN if too short).
    sem : float
        Standard error of the mean, sqrt(g var / n_samples), var with ddof=1 and g the
        statistical inefficiency of the window (NaN if too short).
    correlation_strain : float
        g times the sample spacing, in strain: the strain between effectively independent
        samples (about twice the decay strain for an exponential correlation; NaN if too short).
    n_samples : int
        Samples in the window.
    drift_z : float
        (mean of the second half - mean of the first half) / sqrt(sem_1^2 + sem_2^2), each
        half's sem from its own g (NaN if too short).
    converged : bool
        sem <= precision |mean|, strain_steady >= strain_steady_min and
        |drift_z| <= :data:`DRIFT_Z_MAX`.
    stop : bool
        Converged, or the series has reached ``strain_max``.
    reason : str
        ``"precision"`` (converged), ``"strain_max"`` (not converged, at strain_max) or
        ``"running"``.
    """

    strain_transient: float
    strain_steady: float
    mean: float
    sem: float
    correlation_strain: float
    n_samples: int
    drift_z: float
    converged: bool
    stop: bool
    reason: str


def _sem(data: np.ndarray) -> float:
    return float(np.sqrt(_inefficiency(data) * data.var(ddof=1) / data.size))


def _drift_z(window: np.ndarray) -> float:
    half = window.size // 2
    first, second = window[:half], window[half:]
    diff = float(second.mean() - first.mean())
    scale = float(np.hypot(_sem(first), _sem(second)))
    if scale == 0.0:
        return 0.0 if diff == 0.0 else float(np.copysign(np.inf, diff))
    return diff / scale


def _check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    ok = np.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name}={value!r}: must be finite and {bound}")
    return value


def first_crossing(values: np.ndarray, max_fraction: float = MAX_TRANSIENT_FRACTION) -> int:
    """Index where the series first reaches the mean of its second half (from either side).

    A start-up never ends before it: the elastic loading of a quasi-static run from a relaxed
    packing (sigma_xy from about 0 up to sigma_y over a strain of a few sigma_y / G) or the
    relaxation of a chained run from the higher stress of the previous rate. Noise makes the
    statistical-inefficiency rule of :func:`detect_transient` miss a start-up that is short
    against the series, so :func:`steady_state` starts its window at the later of the two.
    Capped at ``max_fraction`` of the series, as the transient is.
    """
    data = _as_1d("values", values)
    n = data.size
    if n < 2:
        return 0
    level = float(data[n // 2 :].mean())
    side = np.sign(data[0] - level)
    if side == 0:
        return 0
    crossed = np.flatnonzero(np.sign(data - level) != side)
    first = int(crossed[0]) if crossed.size else n
    return min(first, int(max_fraction * n))


def steady_state(
    strain: np.ndarray,
    values: np.ndarray,
    *,
    precision: float,
    strain_steady_min: float,
    strain_max: float,
    strain_window: float | None = None,
    strain_transient_min: float = 0.0,
) -> SteadyState:
    """Steady mean of a running sheared series, its error, and whether the run may stop.

    The steady window is ``values[t0:]`` with t0 the later of :func:`detect_transient` and
    :func:`first_crossing` (``strain_window`` None), or the last ``strain_window`` strain
    units, ``strain >= strain[-1] - strain_window`` (to a relative 1e-9). On the window of n
    samples with spacing dgamma,

        mean = sum x_i / n,   sem = sqrt(g var / n),   correlation_strain = g dgamma,

    with g = :func:`statistical_inefficiency` of the window, and the drift test compares the
    halves, drift_z = (mean_2 - mean_1) / sqrt(sem_1^2 + sem_2^2). The run is converged when

        sem <= precision |mean|,  strain_steady >= strain_steady_min,  |drift_z| <= DRIFT_Z_MAX,

    and stops when converged (reason ``"precision"``) or when strain[-1] >=
    strain_max (1 - 1e-9) (reason ``"strain_max"``); otherwise it goes on (``"running"``).
    A series or window of fewer than :data:`MIN_STOP_SAMPLES` samples is not analysed (NaN
    statistics, not converged). The result depends on the arrays only, so a resumed run
    decides as an uninterrupted one.

    Parameters
    ----------
    strain
        Shape (n,): strictly increasing, equally spaced strain of the samples (dimensionless).
    values
        Shape (n,): the quantity, e.g. sigma_xy (in E*).
    precision
        Requested relative standard error of the mean, > 0 (e.g. 0.01).
    strain_steady_min
        Shortest accepted steady window, in strain, >= 0 and <= ``strain_max``.
    strain_max
        Strain at which the run stops anyway, > 0.
    strain_window
        None: detect the transient. A number > 0: the window is the last ``strain_window``
        strain units (the fixed "last N strain units" choice).
    strain_transient_min
        The window never starts before this strain (>= 0): a start-up whose stress creeps up
        over a few strain units under large fluctuations (quasi-static runs from a relaxed
        packing) escapes both detections.

    Returns
    -------
    SteadyState

    Raises
    ------
    ValueError
        A bad argument (named in the message with its value), ``strain`` not strictly
        increasing, or arrays not one-dimensional, of different shapes, or holding NaN or inf.
    """
    precision = _check_positive("precision", precision)
    strain_steady_min = _check_positive("strain_steady_min", strain_steady_min, allow_zero=True)
    strain_max = _check_positive("strain_max", strain_max)
    if strain_steady_min > strain_max:
        raise ValueError(
            f"strain_steady_min={strain_steady_min!r}: must not exceed strain_max={strain_max!r}"
        )
    if strain_window is not None:
        strain_window = _check_positive("strain_window", strain_window)
    strain_transient_min = _check_positive("strain_transient_min", strain_transient_min,
                                           allow_zero=True)
    if strain_transient_min + strain_steady_min > strain_max:
        raise ValueError(
            f"strain_transient_min={strain_transient_min!r}: plus "
            f"strain_steady_min={strain_steady_min!r} must not exceed strain_max={strain_max!r}"
        )
    strain, values = _series(strain, values)
    steps = np.diff(strain)
    if np.any(steps <= 0.0):
        bad = int(np.flatnonzero(steps <= 0.0)[0])
        raise ValueError(
            f"strain[{bad + 1}]={float(strain[bad + 1])!r}: strain must be strictly increasing "
            f"(strain[{bad}]={float(strain[bad])!r})"
        )
    n = strain.size
    at_max = n > 0 and strain[-1] >= strain_max * (1.0 - STRAIN_MAX_RTOL)
    if strain_window is None:
        start = (max(detect_transient(values), first_crossing(values))
                 if n >= MIN_STOP_SAMPLES else 0)
    else:
        cut = strain[-1] - strain_window - STRAIN_MAX_RTOL * strain_window if n else 0.0
        start = int(np.searchsorted(strain, cut, side="left"))
    start = max(start, int(np.searchsorted(strain, strain_transient_min * (1 - STRAIN_MAX_RTOL))))
    window = values[start:]
    n_window = window.size
    if n < MIN_STOP_SAMPLES or n_window < MIN_STOP_SAMPLES:
        nan = float("nan")
        return SteadyState(
            strain_transient=float(strain[start]) if n_window else nan,
            strain_steady=float(strain[-1] - strain[start]) if n_window else nan,
            mean=float(window.mean()) if n_window else nan,
            sem=nan,
            correlation_strain=nan,
            n_samples=int(n_window),
            drift_z=nan,
            converged=False,
            stop=bool(at_max),
            reason="strain_max" if at_max else "running",
        )
    g = _inefficiency(window)
    mean = float(window.mean())
    sem = float(np.sqrt(g * window.var(ddof=1) / n_window))
    strain_steady = float(strain[-1] - strain[start])
    drift_z = _drift_z(window)
    converged = bool(
        sem <= precision * abs(mean)
        and strain_steady >= strain_steady_min
        and abs(drift_z) <= DRIFT_Z_MAX
    )
    if converged:
        reason = "precision"
    elif at_max:
        reason = "strain_max"
    else:
        reason = "running"
    return SteadyState(
        strain_transient=float(strain[start]),
        strain_steady=strain_steady,
        mean=mean,
        sem=sem,
        correlation_strain=g * strain_steady / (n_window - 1),
        n_samples=int(n_window),
        drift_z=drift_z,
        converged=converged,
        stop=bool(converged or at_max),
        reason=reason,
    )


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
    data = _as_1d("sigma", sigma)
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
        threshold = _check_positive("min_drop", min_drop, allow_zero=True)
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
