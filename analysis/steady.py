"""Steady-state averages of sheared time series and their statistical errors.

A run at constant shear rate gdot is sampled along the strain gamma = gdot t. After a start-up
transient (about 1-2 strain units) the stresses fluctuate around a steady value; the steady part
is the window gamma >= gamma_min (paper: the last 80 of 100 strain units). The samples in the
window are correlated, so the error of their mean needs their correlation.

The error (one estimator for the stop rule and the tables)
----------------------------------------------------------
:func:`mean_errors` sums the autocovariance of the window up to its first zero crossing
(pymbar's cut), corrects the sum for the subtraction of the mean, and multiplies the standard
error by a small-sample Student factor t_{0.975, dof} / 1.96 (dof = n_eff / 2 for one series,
3 n_eff / 4 for the three stresses of a run, n_eff = n / g effectively independent samples),
so that mean +- 1.96 sem is a 95% interval even on windows of a few effective samples. The
stresses of one run (sigma, N1, N2) share one statistical inefficiency, from their mean
autocorrelation. The stop rule (:func:`analysis.stoprule.steady_state`), the flow table
(:func:`steady_stresses`) and the quasi-static table
(:func:`analysis.campaign.quasistatic_record`) all use it. An error is *reliable* when
n_eff >= :data:`MIN_EFFECTIVE_SAMPLES` and the Flyvbjerg-Petersen blocking curve has reached
its plateau at it (:func:`blocking_plateau`).

Why (``bench/error_coverage.out``): the errors of DRIVER_VERSION 2 were about half the
scatter between seeds. On the default campaign's windows (150-250 samples at g of 15-60,
n_eff of 3-13) the plain sqrt(g var / n) with pymbar's g (cut at the first zero crossing of
the mean-subtracted autocorrelation, which is low by about the variance of the mean at every
lag) and the tables' blocking error at the Lee-Needs-Towler block size are both 20-50% low,
and their own scatter (few effective samples) makes the intervals miss more often still; the
stop rule then stopped each run at the first check where its error happened to be small. The
coverage of the old rule's +-1.96 sem at its stop was 0.65 on stationary AR(1) series.

Block averaging (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)), :func:`block_sem`: the
series of n samples is repeatedly halved by averaging neighbouring pairs. At level k (blocks of
B = 2^k samples, n_k blocks with means b_i) the standard error estimate is

    s_k = sqrt( sum_i (b_i - mean)^2 / (n_k (n_k - 1)) ),

which grows with k until the blocks are longer than the correlation time and then levels off.
The block size used is the smallest B satisfying the criterion of Lee, Needs & Towler
(Phys. Rev. B 84, 115119 (2011)), B^3 > 2 n (s_k / s_0)^4.

The stop rule (:mod:`analysis.stoprule`) and the quasi-static tables use these errors; the
stress drops of a quasi-static series are in :mod:`analysis.drops`. Chodera's criterion
(J. Chem. Theory Comput. 12, 1799 (2016), ``pymbar.timeseries.detect_equilibration``: the
start maximising (n - t0) / g(t0), :func:`detect_transient`), which the stop rule used
before, picks the start where g happens to be low and so biases the error low; it is kept
for comparison, as is :func:`statistical_inefficiency`, pymbar's g.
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
    """Average of a quantity over the steady window, with its error (:func:`mean_error`).

    Attributes
    ----------
    mean : float
        Mean of the samples in the window (units of the quantity).
    std : float
        Standard deviation of the samples (ddof=1).
    sem : float
        The error of the mean, :attr:`MeanError.sem` (small-sample factor included).
    n_samples : int
        Samples in the window.
    g : float
        Statistical inefficiency, in samples.
    n_eff : float
        Effectively independent samples n / g.
    dof : float
        Degrees of freedom of the error.
    sem_reliable : bool
        :attr:`MeanError.reliable`: n_eff >= :data:`MIN_EFFECTIVE_SAMPLES` and the blocking
        curve's plateau at the error.
    """

    mean: float
    std: float
    sem: float
    n_samples: int
    g: float
    n_eff: float
    dof: float
    sem_reliable: bool


def as_1d(name: str, values: object) -> np.ndarray:
    """``values`` as a one-dimensional, finite float array (ValueError naming ``name``)."""
    array = np.asarray(values, dtype=float)
    if array.ndim != 1:
        shapes = {name: array.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: {name} must be one-dimensional")
    require_finite(array, name)
    return array


def as_series(strain: object, values: object) -> tuple[np.ndarray, np.ndarray]:
    """``strain`` and ``values`` as one-dimensional, finite arrays of equal shape."""
    strain = as_1d("strain", strain)
    values = as_1d("values", values)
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
    strain = as_1d("strain", strain)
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
    data = as_1d("values", values)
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


# --------------------------------------------------------------------------------------------
# The error of a correlated mean: one estimator for the stop rule and the tables
# --------------------------------------------------------------------------------------------

#: Fewest effective samples n/g for an error to count as reliable, and for a run to stop on
#: precision: below it the error of the error is large (its Student factor t_{0.975,
#: n_eff - 1} / 1.96 exceeds 1.07) and the blocking curve rarely reaches its plateau.
MIN_EFFECTIVE_SAMPLES = 20
#: The autocovariance sum runs over at most this fraction of the window: the correction of
#: the mean subtraction, n / (n - W), then stays below 2.
MAX_LAG_FRACTION = 0.25
#: Lags t <= MIN_LAG are always summed, even where the autocovariance is <= 0 (pymbar's
#: ``mintime``).
MIN_LAG = 3
#: Normal 97.5% quantile: the per-run errors are scaled so that +-Z95 of them is the Student
#: 95% interval.
Z95 = 1.959963984540054


@dataclass(frozen=True)
class MeanError:
    """The mean of a correlated series and its error (:func:`mean_error`).

    Attributes
    ----------
    mean : float
        Mean of the samples (units of the quantity).
    sem : float
        The error of the mean: ``sem_raw`` times the small-sample factor
        t_{0.975, dof} / 1.96, so that mean +- 1.96 sem is the Student 95% interval. This is the
        error the stop rule, the tables and the fits use.
    sem_raw : float
        sqrt(var_mean), the standard error before the small-sample factor.
    var : float
        Variance of the samples, corrected for the subtraction of the mean, Gamma~(0) + var_mean.
    g : float
        Statistical inefficiency n var_mean / var, in samples (>= 1).
    n_samples : int
        Samples n.
    n_eff : float
        Effectively independent samples n / g.
    dof : float
        Degrees of freedom of the error, max(n_eff k / (k + 1), 1) for k series pooled
        (n_eff / 2 for one).
    max_lag : int
        Largest lag summed into var_mean.
    plateau : bool
        The blocking curve agrees with the error (:func:`blocking_plateau`).
    reliable : bool
        n_eff >= :data:`MIN_EFFECTIVE_SAMPLES` and ``plateau``.
    """

    mean: float
    sem: float
    sem_raw: float
    var: float
    g: float
    n_samples: int
    n_eff: float
    dof: float
    max_lag: int
    plateau: bool
    reliable: bool


def _autocovariance(data: np.ndarray) -> np.ndarray:
    """Gamma~(t) = sum_{i < n-t} dx_i dx_{i+t} / (n - t), t = 0 .. n-1, by FFT (dx = x - mean)."""
    n = data.size
    dx = data - data.mean()
    nfft = 1 << (2 * n - 1).bit_length()  # zero-padded to >= 2n: no circular wrap-around
    spectrum = np.fft.rfft(dx, nfft)
    sums = np.fft.irfft(spectrum.real**2 + spectrum.imag**2, nfft)[:n]
    return sums / (n - np.arange(n))


def _pooled_sum(acovs: list[np.ndarray], n: int) -> tuple[float, float, int]:
    """(S, W, M) of the autocorrelation sum of series of n samples with autocovariances
    ``acovs`` (each with acov[0] > 0): S = 1 + 2 sum_{t <= M} (1 - t/n) rho(t), rho the mean of
    their normalised autocovariances, M + 1 its first lag t > MIN_LAG with rho(t) <= 0 (at most
    MAX_LAG_FRACTION n), W = 1 + 2 sum_{t <= M} (1 - t/n)."""
    rho = np.mean([acov / acov[0] for acov in acovs], axis=0)
    lag_cap = min(max(int(MAX_LAG_FRACTION * n), 1), n - 1)
    lags = np.arange(1, lag_cap + 1)
    weights = 1.0 - lags / n
    stop = np.flatnonzero((rho[1 : lag_cap + 1] <= 0.0) & (lags > MIN_LAG))
    end = int(stop[0]) if stop.size else lag_cap  # lags 1 .. end are summed (pymbar's cut)
    total_weight = 1.0 + 2.0 * float(np.sum(weights[:end]))
    total = 1.0 + 2.0 * float(np.sum(weights[:end] * rho[1 : end + 1]))
    return total, total_weight, end


def _student_factor(dof: float) -> float:
    """t_{0.975, dof} / z_{0.975}."""
    from scipy.special import stdtrit  # imported here: the stop rule's jobs start faster

    return float(stdtrit(dof, 0.975)) / Z95


def blocking_plateau(values: np.ndarray, sem_raw: float, dof: float) -> bool:
    """Whether the Flyvbjerg-Petersen blocking curve of ``values`` has levelled off at the
    autocorrelation error ``sem_raw``.

    True when :func:`block_sem` meets the Lee-Needs-Towler block-size criterion at a level of
    at least :data:`MIN_BLOCKS` blocks and its blocked error s_b there agrees with
    ``sem_raw``: |ln(s_b / sem_raw)| <= 2 sqrt(1 / (2 (n_b - 1)) + 1 / (2 dof)), twice the
    combined relative error of the two estimates (n_b blocks, ``dof`` degrees of freedom).
    A window too short for its correlation time never reaches the criterion; an
    autocorrelation sum that missed a slow component disagrees with the blocks.
    """
    data = as_1d("values", values)
    sem_block, size, met = block_sem(data, min_blocks=MIN_BLOCKS)
    n_blocks = data.size // size
    if not met or n_blocks < MIN_BLOCKS:
        return False
    if sem_raw <= 0.0 or sem_block <= 0.0:
        return sem_raw == sem_block
    tolerance = 2.0 * np.sqrt(1.0 / (2.0 * (n_blocks - 1)) + 1.0 / (2.0 * dof))
    return bool(abs(np.log(sem_block / sem_raw)) <= tolerance)


def mean_errors(series: Mapping[str, np.ndarray]) -> dict[str, MeanError]:
    """Means of k series sampled together (the stresses of one run) and their errors.

    The one estimator of the project (:func:`mean_error` is its k = 1 case). With
    Gamma~_q(t) = sum_{i < n-t} dx_i dx_{i+t} / (n - t) (dx = x - mean) the autocovariance of
    series q and rho(t) the mean over the k series of Gamma~_q(t) / Gamma~_q(0) (the
    components of the stress decorrelate by the same rearrangements; one g per run, from
    k times the data),

        var_mean_q = Gamma~_q(0) S / (n - W),
        S = 1 + 2 sum_{t=1}^{M} (1 - t/n) rho(t),   W = 1 + 2 sum_{t=1}^{M} (1 - t/n),

    where M + 1 is the first lag t > :data:`MIN_LAG` with rho(t) <= 0 (pymbar's cut), at most
    :data:`MAX_LAG_FRACTION` n. Divided by n instead of n - W this is pymbar's (and the old
    stop rule's) g var / n; but subtracting the mean lowers every Gamma~(t) by about
    var_mean, so that sum is low by the factor 1 - W / n (W of 20-50 on windows of 150-250
    samples), which the division by n - W removes. Then, for each series,

        var_q = Gamma~_q(0) + var_mean_q,   g = n var_mean_q / var_q,   n_eff = n / g,
        dof = max(n_eff k / (k + 1), 1),    sem_q = sqrt(var_mean_q) t_{0.975, dof} / 1.96.

    dof: for one series Bartlett's n / (2M + 1) for a truncated autocovariance sum (its
    relative variance is 2 (2M + 1) / n) with the cut M about g, n_eff / 2; averaging k
    estimates whose errors correlate with coefficient 1/2 multiplies it by 2k / (k + 1). The
    Student factor makes mean +- 1.96 sem a 95% interval although the error rests on a few
    effective samples (``bench/error_coverage.out``: on stationary AR(1) windows of 200
    samples with g = 15-60 it covers the true mean in about 92% of the series, the plain
    estimator in about 82%; on the default campaign's pairs of seeds the rms of
    (x1 - x2) / sqrt(sem1^2 + sem2^2) is about 1). ``reliable`` requires
    n_eff >= :data:`MIN_EFFECTIVE_SAMPLES` and the blocking curve's plateau at the error
    (:func:`blocking_plateau`). Constant series get a zero error and take no part in rho.

    Parameters
    ----------
    series
        Name -> shape (n,), n >= 2, the same n for all: the samples, equally spaced in time
        or strain.

    Returns
    -------
    dict
        Name -> :class:`MeanError`, in the order of ``series``.

    Raises
    ------
    ValueError
        No series, fewer than 2 samples, series of different lengths, or one not
        one-dimensional or holding NaN or inf.
    """
    data = {name: as_1d(name, values) for name, values in series.items()}
    if not data:
        raise ValueError("series={}: need at least one series")
    sizes = {name: x.size for name, x in data.items()}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"shapes {sizes} do not satisfy: series of equal length")
    n = next(iter(sizes.values()))
    if n < 2:
        raise ValueError(f"len(values)={n!r}: need at least 2 samples")
    return pooled_errors(data, plateau=True)


def mean_error(values: np.ndarray) -> MeanError:
    """Mean of one correlated series and its error: :func:`mean_errors` with k = 1.

    Parameters
    ----------
    values
        Shape (n,), n >= 2: the samples, equally spaced in time or strain.

    Returns
    -------
    MeanError

    Raises
    ------
    ValueError
        Fewer than 2 samples, or ``values`` not one-dimensional or holding NaN or inf.
    """
    data = as_1d("values", values)
    if data.size < 2:
        raise ValueError(f"len(values)={data.size!r}: need at least 2 samples")
    return pooled_errors({"values": data}, plateau=True)["values"]


def pooled_errors(data: Mapping[str, np.ndarray], plateau: bool = False) -> dict[str, MeanError]:
    """:func:`mean_errors` of validated arrays of one length n >= 2; ``plateau`` False skips
    the blocking check (``plateau`` and ``reliable`` are then False)."""
    n = next(iter(data.values())).size
    acovs = {name: _autocovariance(x) for name, x in data.items()}
    live = [acov for acov in acovs.values() if acov[0] > 0.0]
    out: dict[str, MeanError] = {}
    if live:
        total, total_weight, end = _pooled_sum(live, n)
        # each summed lag was low by var_mean: E[raw sum] = var_mean (n - total_weight)
        scale = max(total, 0.0) / (n - total_weight)
        k = len(live)
    for name, x in data.items():
        mean = float(x.mean())
        acov = acovs[name]
        var_mean = float(acov[0] * scale) if acov[0] > 0.0 else 0.0
        if var_mean <= 0.0:  # no fluctuations (or none resolved): no error
            out[name] = MeanError(mean=mean, sem=0.0, sem_raw=0.0, var=max(float(acov[0]), 0.0),
                                  g=1.0, n_samples=n, n_eff=float(n), dof=max(0.5 * n, 1.0),
                                  max_lag=end if live else 0, plateau=False, reliable=False)
            continue
        var = float(acov[0] + var_mean)
        g = max(n * var_mean / var, 1.0)
        n_eff = n / g
        dof = max(n_eff * k / (k + 1.0), 1.0)
        sem_raw = float(np.sqrt(var_mean))
        on_plateau = plateau and blocking_plateau(x, sem_raw, dof)
        out[name] = MeanError(
            mean=mean, sem=sem_raw * _student_factor(dof), sem_raw=sem_raw, var=var, g=g,
            n_samples=n, n_eff=n_eff, dof=dof, max_lag=end, plateau=on_plateau,
            reliable=bool(n_eff >= MIN_EFFECTIVE_SAMPLES and on_plateau),
        )
    return out


def _error(data: np.ndarray, plateau: bool = False) -> MeanError:
    """:func:`mean_error` of a validated array of n >= 2 samples."""
    return pooled_errors({"values": data}, plateau=plateau)["values"]


def steady_average(
    strain: np.ndarray,
    values: np.ndarray,
    strain_min: float,
    min_samples: int = MIN_SAMPLES,
) -> SteadyAverage:
    """Mean, spread and error of ``values`` over the window ``strain >= strain_min``.

    The error is :func:`mean_error`'s, the one the stop rule uses.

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

    Returns
    -------
    SteadyAverage

    Raises
    ------
    ValueError
        Fewer than ``min_samples`` (and at least 2) samples in the window, or bad input
        arrays (shapes, NaN or inf).
    """
    strain, values = as_series(strain, values)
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
    error = mean_error(window)
    return SteadyAverage(
        mean=error.mean,
        std=float(window.std(ddof=1)),
        sem=error.sem,
        n_samples=n,
        g=error.g,
        n_eff=error.n_eff,
        dof=error.dof,
        sem_reliable=error.reliable,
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

    each computed sample by sample and then averaged over ``strain >= strain_min``, their
    errors from :func:`mean_errors` of the three together (the stop rule's estimator, one g
    for the run); each extra column's from :func:`mean_error` alone.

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
        ``sigma``, ``N1``, ``N2`` and each extra name, each with ``_std``, ``_sem`` (the error
        of the mean, its small-sample factor included) and ``_neff`` (effectively independent
        samples) companions; ``n_samples``; ``strain_total`` (largest strain reached);
        ``sem_reliable`` (1.0 if the errors of sigma, N1 and N2 are all reliable,
        :attr:`MeanError.reliable`, else 0.0).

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
    stresses = {
        "sigma": frame["sigma_xy"].to_numpy(dtype=float),
        "N1": (frame["sigma_xx"] - frame["sigma_yy"]).to_numpy(dtype=float),
        "N2": (frame["sigma_yy"] - frame["sigma_zz"]).to_numpy(dtype=float),
    }
    strain, _ = as_series(strain, stresses["sigma"])
    mask = steady_window(strain, strain_min)
    n = int(mask.sum())
    required = max(int(min_samples), 2)
    if n < required:
        raise ValueError(
            f"steady window strain >= {float(strain_min)} holds {n} samples "
            f"(need {required}); the series ends at strain {float(strain.max())}"
        )
    windows = {name: as_1d(name, x)[mask] for name, x in stresses.items()}
    errors = pooled_errors(windows, plateau=True)
    for name, column in extra.items():
        windows[name] = as_1d(name, frame[column].to_numpy(dtype=float))[mask]
        errors[name] = _error(windows[name], plateau=True)
    out: dict[str, float] = {}
    for name, error in errors.items():
        out[name] = error.mean
        out[f"{name}_std"] = float(windows[name].std(ddof=1))
        out[f"{name}_sem"] = error.sem
        out[f"{name}_neff"] = error.n_eff
    out["n_samples"] = float(n)
    out["strain_total"] = float(strain.max())
    out["sem_reliable"] = 1.0 if all(errors[q].reliable for q in stresses) else 0.0
    return out


# --------------------------------------------------------------------------------------------
# Statistical inefficiency and start-up transient (pymbar's g, Chodera's criterion)
# --------------------------------------------------------------------------------------------

#: Candidate window starts on the coarse grid of :func:`detect_transient` (and again on its
#: refinement).
N_CANDIDATES = 64
#: Best coarse candidates around which :func:`detect_transient` refines its grid.
N_REFINED = 3
#: The transient may take at most this fraction of the series (the steady window is at least
#: the rest).
MAX_TRANSIENT_FRACTION = 0.5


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
    data = as_1d("values", values)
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
    The result depends on the array only (deterministic). DRIVER_VERSION 2's stop rule
    started its window here; it no longer does (maximising n / g selects the starts where g
    is low by chance, :func:`steady_state`), and ``bench/error_coverage.py`` measures the
    effect.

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
    data = as_1d("values", values)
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
