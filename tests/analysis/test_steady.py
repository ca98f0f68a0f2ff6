"""Steady-state averages: windows, block-averaging errors of correlated series."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.steady import block_sem, steady_average, steady_stresses, steady_window


def ar1(rng: np.random.Generator, n: int, rho: float, mean: float, sd: float) -> np.ndarray:
    """AR(1) series with stationary standard deviation ``sd`` and lag-1 correlation rho."""
    noise = rng.normal(0.0, sd * np.sqrt(1 - rho**2), n)
    out = np.empty(n)
    out[0] = rng.normal(0.0, sd)
    for i in range(1, n):
        out[i] = rho * out[i - 1] + noise[i]
    return mean + out


def true_sem(n: int, rho: float, sd: float) -> float:
    """Standard error of the mean of an AR(1) series (large n)."""
    return sd * np.sqrt((1 + rho) / (1 - rho) / n)


def test_window_mask():
    strain = np.linspace(0, 100, 101)
    mask = steady_window(strain, 20.0)
    assert mask.sum() == 81 and not mask[19] and mask[20]


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9])
def test_block_sem_recovers_correlated_error(rho):
    """Over many seeded replicas the blocked SEM matches the analytic one within 20%."""
    rng = np.random.default_rng(7)
    n, sd = 4096, 2.0
    estimates = [block_sem(ar1(rng, n, rho, 0.0, sd))[0] for _ in range(40)]
    assert np.mean(estimates) == pytest.approx(true_sem(n, rho, sd), rel=0.2)


def test_naive_error_underestimates_correlated_series(rng):
    values = ar1(rng, 4096, 0.95, 0.0, 1.0)
    naive = values.std(ddof=1) / np.sqrt(values.size)
    assert block_sem(values)[0] > 3 * naive


def test_steady_average_uses_window_only(rng):
    strain = np.linspace(0, 100, 2001)
    values = np.where(strain < 20, 10.0, 0.0) + ar1(rng, strain.size, 0.3, 1.5, 0.1)
    avg = steady_average(strain, values, 20.0)
    assert avg.n_samples == int((strain >= 20).sum())
    assert abs(avg.mean - 1.5) < 4 * avg.sem
    assert avg.std == pytest.approx(0.1, rel=0.1)
    assert avg.sem_reliable
    assert avg.n_eff == pytest.approx(avg.n_samples / avg.g)


def test_short_window_raises_with_values():
    strain = np.linspace(0, 10, 11)
    with pytest.raises(ValueError, match=r"^steady window strain >= 8\.0 holds 3 samples "
                       r"\(need 5\); the series ends at strain 10\.0$"):
        steady_average(strain, strain, 8.0, min_samples=5)


def test_nan_raises():
    strain = np.linspace(0, 10, 40)
    values = np.ones(40)
    values[3] = np.nan
    with pytest.raises(ValueError, match=r"^values has 1 non-finite value\(s\) at indices \[3\]$"):
        steady_average(strain, values, 0.0)


def test_steady_stresses(rng):
    n = 1000
    strain = np.linspace(0, 50, n)
    frame = pd.DataFrame(
        {
            "strain": strain,
            "sigma_xx": 0.30 + 0.01 * rng.normal(size=n),
            "sigma_yy": 0.10 + 0.01 * rng.normal(size=n),
            "sigma_zz": 0.15 + 0.01 * rng.normal(size=n),
            "sigma_xy": 0.05 + 0.01 * rng.normal(size=n),
            "Z": 7.0 + 0.1 * rng.normal(size=n),
        }
    )
    out = steady_stresses(frame, 10.0, extra={"Z": "Z"})
    assert out["sigma"] == pytest.approx(0.05, abs=0.002)
    assert out["N1"] == pytest.approx(0.20, abs=0.003)
    assert out["N2"] == pytest.approx(-0.05, abs=0.003)
    assert out["Z"] == pytest.approx(7.0, abs=0.03)
    assert out["strain_total"] == 50.0
    assert out["N1_sem"] > 0 and out["N1_std"] == pytest.approx(0.01 * np.sqrt(2), rel=0.1)
    with pytest.raises(KeyError, match=r"time series lacks column\(s\) \['sigma_zz'\]"):
        steady_stresses(frame.drop(columns="sigma_zz"), 10.0)


#: The stop rule's verdict on :func:`_reference_series`, as of each DRIVER_VERSION: a change of
#: the estimator changes the runs it stops, so it must rerun them (analysis/codehash.py).
_VERDICT_1 = dict(strain_transient=1.16, strain_steady=3.84, mean=1.0000082138722548,
                  sem=0.0030935652269723567, n_samples=193, drift_z=1.0435418363629765,
                  reason="precision")
PINNED_VERDICTS = {
    1: _VERDICT_1,
    2: _VERDICT_1,  # the shear runs' end state re-read from their last checkpoint
    # issue 18: analysis.steady.mean_errors (pymbar's sum corrected for the mean's
    # subtraction, sigma_xy pooled with N1 and N2, a Student factor), the window from
    # strain_transient_min, a precision stop only with n_eff >= 20 and the blocking plateau
    3: dict(strain_transient=1.0, strain_steady=4.0, mean=0.9981741684274558,
            sem=0.003070765106519786, n_samples=201, n_eff=199.73440220397055,
            drift_z=1.2764079184106276, reason="precision"),
}


def _reference_series() -> tuple[np.ndarray, np.ndarray]:
    """A start-up transient and deterministic, aperiodic fluctuations: no random numbers,
    whose streams may change between numpy versions."""
    strain = np.arange(0.0, 5.0001, 0.02)
    values = (1 - np.exp(-strain / 0.3) + 0.05 * np.sin(37.1 * strain)
              + 0.03 * np.sin(91.7 * strain + 1) + 0.02 * np.sin(211.3 * strain**1.5))
    return strain, values


def test_the_stop_rule_is_pinned_to_the_driver_version():
    """Fails when the stop rule's verdict changes without analysis.codehash.DRIVER_VERSION:
    bump it (every shear and quasi-static run then reruns) and pin the new verdict here."""
    from analysis.codehash import DRIVER_VERSION
    from analysis.stoprule import StopRule, steady_state

    strain, values = _reference_series()
    # since DRIVER_VERSION 3 the runs pool the error of sigma_xy with N1 and N2
    companions = {"N1": 0.4 + 0.04 * np.sin(53.3 * strain + 2) + 0.03 * np.sin(17.9 * strain),
                  "N2": -0.1 + 0.02 * np.sin(131.1 * strain**1.2)}
    verdict = steady_state(strain, values, StopRule(0.05, 2, 5, strain_transient_min=1.0),
                           companions=companions if DRIVER_VERSION >= 3 else None)
    pinned = dict(PINNED_VERDICTS[DRIVER_VERSION])
    message = "the stop rule's verdict changed: bump analysis.codehash.DRIVER_VERSION, pin it"
    assert verdict.reason == pinned.pop("reason"), message
    assert {key: getattr(verdict, key) for key in pinned} == pytest.approx(pinned, rel=1e-9), \
        message


# --------------------------------------------------------------------------------------------
# The one estimator: mean_error
# --------------------------------------------------------------------------------------------


def ar1_g(rng: np.random.Generator, n: int, g: float) -> np.ndarray:
    """Unit-variance AR(1) series of statistical inefficiency g = (1 + rho) / (1 - rho)."""
    rho = (g - 1.0) / (g + 1.0)
    return ar1(rng, n, rho, 0.0, 1.0)


def exact_sem(n: int, g: float) -> float:
    """Exact standard error of the mean of n unit-variance AR(1) samples."""
    rho = (g - 1.0) / (g + 1.0)
    lags = np.arange(1, n)
    return float(np.sqrt((1.0 + 2.0 * np.sum((1.0 - lags / n) * rho**lags)) / n))


def test_mean_error_covers_on_short_correlated_series():
    """Windows of 200 samples with g = 15-60 (n_eff 3-13, the campaign's): mean +- 1.96 sem
    covers the true mean in at least 88% of 360 series (bench/error_coverage.out: 0.90 and
    more over larger ensembles), where the old stop rule's sqrt(g var / n) covers about 80%."""
    from analysis.steady import mean_error, statistical_inefficiency

    rng = np.random.default_rng(180)
    new, old = [], []
    for k in range(360):
        x = ar1_g(rng, 200, (15.0, 30.0, 60.0)[k % 3])
        error = mean_error(x)
        new.append(abs(error.mean) < 1.959964 * error.sem)
        plain = np.sqrt(statistical_inefficiency(x) * x.var(ddof=1) / x.size)
        old.append(abs(x.mean()) < 1.959964 * plain)
    assert np.mean(new) >= 0.88
    assert np.mean(old) < 0.85  # the test tells the estimators apart


@pytest.mark.parametrize("g", [15.0, 30.0])
def test_mean_error_corrects_the_mean_subtraction(g):
    """The variance of the mean before the small-sample factor is unbiased within 25% on
    windows of 13 and 7 effective samples (a little high at 13, from the noise summed beyond
    the decay); pymbar's sum is 20-40% low there."""
    from analysis.steady import mean_error, statistical_inefficiency

    rng = np.random.default_rng(int(g))
    n = 200
    raw, plain = [], []
    for _ in range(300):
        x = ar1_g(rng, n, g)
        raw.append(mean_error(x).sem_raw ** 2)
        plain.append(statistical_inefficiency(x) * x.var(ddof=1) / n)
    truth = exact_sem(n, g) ** 2
    assert np.mean(raw) == pytest.approx(truth, rel=0.25)
    assert np.mean(plain) < 0.85 * truth


def test_mean_error_small_sample_factor_and_fields(rng):
    from scipy import stats

    from analysis.steady import MIN_EFFECTIVE_SAMPLES, mean_error

    x = ar1_g(rng, 240, 30.0)
    error = mean_error(x)
    assert error.n_samples == 240 and error.mean == pytest.approx(x.mean())
    assert error.n_eff == pytest.approx(240 / error.g)
    assert error.dof == pytest.approx(max(error.n_eff / 2, 1.0))
    assert error.sem == pytest.approx(error.sem_raw * stats.t.ppf(0.975, error.dof) / 1.959964,
                                      rel=1e-6)
    assert error.n_eff < MIN_EFFECTIVE_SAMPLES and not error.reliable


def test_mean_error_reliable_needs_effective_samples_and_the_plateau(rng):
    """White noise and a long correlated series are reliable; the same process over a short
    window is not, nor a series whose slow component the autocorrelation sum misses."""
    from analysis.steady import mean_error

    white = mean_error(rng.normal(size=2000))
    assert white.g == pytest.approx(1.0, abs=0.15) and white.reliable and white.plateau
    long = mean_error(ar1_g(rng, 20000, 15.0))
    assert long.n_eff >= 20 and long.reliable
    assert long.g == pytest.approx(15.0, rel=0.25)
    assert not mean_error(ar1_g(rng, 200, 15.0)).reliable
    constant = mean_error(np.full(50, 2.0))
    assert (constant.sem, constant.reliable) == (0.0, False)
    with pytest.raises(ValueError, match=r"^len\(values\)=1: need at least 2 samples$"):
        mean_error([1.0])


def test_steady_stresses_reports_effective_samples(rng):
    n = 3000
    strain = np.linspace(0, 60, n)
    frame = pd.DataFrame({"strain": strain, "sigma_xx": 0.3 + 0.01 * rng.normal(size=n),
                          "sigma_yy": 0.1 + 0.01 * rng.normal(size=n),
                          "sigma_zz": 0.15 + 0.01 * rng.normal(size=n),
                          "sigma_xy": 0.05 + 0.01 * rng.normal(size=n)})
    out = steady_stresses(frame, 10.0)
    for q in ("sigma", "N1", "N2"):
        assert out[f"{q}_neff"] == pytest.approx(out["n_samples"], rel=0.2)
    assert out["sem_reliable"] == 1.0
    frame["sigma_xy"] = 0.05 + 0.01 * ar1_g(rng, n, 1000.0)  # n_eff of 2.5 in the window
    assert steady_stresses(frame, 10.0)["sem_reliable"] == 0.0


def test_mean_errors_pool_the_stresses(rng):
    """Three series of one run share one g (from their mean autocorrelation), with 3 n_eff / 4
    degrees of freedom; each keeps its own variance; a constant one gets no error and takes no
    part; mismatched lengths are refused."""
    from scipy import stats

    from analysis.steady import mean_errors

    series = {"sigma": 1.0 + 0.1 * ar1_g(rng, 300, 20.0),
              "N1": 0.5 + 0.3 * ar1_g(rng, 300, 40.0),
              "N2": -0.2 + 0.05 * ar1_g(rng, 300, 30.0)}
    errors = mean_errors(series)
    assert list(errors) == ["sigma", "N1", "N2"]
    gs = {e.g for e in errors.values()}
    assert len({round(g, 12) for g in gs}) == 1
    for name, e in errors.items():
        assert e.mean == pytest.approx(series[name].mean())
        assert e.dof == pytest.approx(0.75 * e.n_eff)
        assert e.sem == pytest.approx(e.sem_raw * stats.t.ppf(0.975, e.dof) / 1.959964,
                                      rel=1e-6)
        assert e.sem_raw == pytest.approx(np.sqrt(e.g * e.var / 300), rel=1e-12)
    assert errors["N1"].sem_raw > errors["sigma"].sem_raw > errors["N2"].sem_raw
    with_constant = mean_errors(series | {"Z": np.full(300, 7.0)})
    assert with_constant["Z"].sem == 0.0
    assert with_constant["sigma"].sem == pytest.approx(errors["sigma"].sem, rel=1e-12)
    with pytest.raises(ValueError, match=r"do not satisfy: series of equal length"):
        mean_errors({"a": np.ones(10), "b": np.ones(11)})
