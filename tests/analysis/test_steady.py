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
    assert avg.block_size * avg.n_blocks <= avg.n_samples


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
    from analysis.steady import steady_state

    verdict = steady_state(*_reference_series(), precision=0.05, strain_steady_min=2,
                           strain_max=5, strain_window=None, strain_transient_min=1.0)
    pinned = dict(PINNED_VERDICTS[DRIVER_VERSION])
    message = "the stop rule's verdict changed: bump analysis.codehash.DRIVER_VERSION, pin it"
    assert verdict.reason == pinned.pop("reason"), message
    assert {key: getattr(verdict, key) for key in pinned} == pytest.approx(pinned, rel=1e-9), \
        message
