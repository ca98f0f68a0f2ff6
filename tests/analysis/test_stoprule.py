"""Stop rule of sheared runs: statistical inefficiency, transient, convergence, stress drops."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.signal import lfilter

from analysis import steady, stoprule
from analysis.drops import stress_drops
from analysis.steady import (
    MIN_EFFECTIVE_SAMPLES,
    detect_transient,
    statistical_inefficiency,
    steady_average,
)
from analysis.stoprule import DRIFT_Z_MAX, MIN_STOP_SAMPLES, SteadyState, StopRule, steady_state

#: Strain between samples (config/paper.yaml samples every 0.02-0.05 strain units).
DGAMMA = 0.02


def ar1(rng: np.random.Generator, n: int, rho: float, sd: float) -> np.ndarray:
    """Zero-mean stationary AR(1) series: standard deviation ``sd``, lag-1 correlation rho."""
    kicks = rng.normal(0.0, sd * np.sqrt(1.0 - rho**2), n)
    kicks[0] = rng.normal(0.0, sd)
    return lfilter([1.0], [1.0, -rho], kicks)


def g_exact(rho: float) -> float:
    """Statistical inefficiency of AR(1): 1 + 2 sum_t rho^t = (1 + rho) / (1 - rho)."""
    return (1.0 + rho) / (1.0 - rho)


def g_direct(x: np.ndarray, mintime: int = 3) -> float:
    """pymbar.timeseries.statistical_inefficiency written as its explicit loop (reference)."""
    n = x.size
    dx = x - x.mean()
    var = np.mean(dx * dx)
    g, t = 1.0, 1
    while t < n - 1:
        c = np.sum(dx[: n - t] * dx[t:]) / ((n - t) * var)
        if c <= 0.0 and t > mintime:
            break
        g += 2.0 * c * (1.0 - t / n)
        t += 1
    return max(g, 1.0)


def start_up(
    seed: int, n: int, amplitude: float, decay: float, tau: float, sd: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Strain, 1 + amplitude exp(-strain/decay) + AR(1) noise (correlation strain tau), rho."""
    strain = DGAMMA * np.arange(n)
    rho = float(np.exp(-DGAMMA / tau))
    values = (
        1.0 + amplitude * np.exp(-strain / decay) + ar1(np.random.default_rng(seed), n, rho, sd)
    )
    return strain, values, rho


def first_stop(
    strain: np.ndarray, values: np.ndarray, every: int, **kwargs: float
) -> tuple[SteadyState, int]:
    """Apply the stop rule as a run would, every ``every`` samples; the first stop and its k."""
    for k in range(every, strain.size + every, every):
        k = min(k, strain.size)
        result = steady_state(strain[:k], values[:k], StopRule(**kwargs))
        if result.stop:
            return result, k
    raise AssertionError("the rule never stopped, not even at the end of the series")


# --------------------------------------------------------------------------------------------
# Statistical inefficiency
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9, 0.97])
def test_statistical_inefficiency_matches_direct_sum(rho):
    """The FFT sums equal pymbar's explicit loop to rounding."""
    x = 3.0 + ar1(np.random.default_rng(11), 700, rho, 0.4)
    assert statistical_inefficiency(x) == pytest.approx(g_direct(x), rel=1e-10)


@pytest.mark.parametrize("rho", [0.3, 0.7, 0.9])
def test_statistical_inefficiency_recovers_ar1(rho):
    """Averaged over seeds, g of an AR(1) series is (1 + rho)/(1 - rho) within 10%."""
    estimates = [
        statistical_inefficiency(ar1(np.random.default_rng(seed), 8000, rho, 1.0))
        for seed in range(12)
    ]
    assert np.mean(estimates) == pytest.approx(g_exact(rho), rel=0.1)


def test_statistical_inefficiency_of_constant_and_white_series():
    assert statistical_inefficiency(np.full(50, 2.5)) == 1.0
    white = np.random.default_rng(3).normal(size=20000)
    assert 1.0 <= statistical_inefficiency(white) < 1.1


# --------------------------------------------------------------------------------------------
# Transient, error and correlation strain of a start-up with known answers
# --------------------------------------------------------------------------------------------

#: amplitude, decay strain, correlation strain tau, noise sd: start-ups of 1-2 strain units.
START_UPS = [(0.5, 0.4, 0.05, 0.02), (1.0, 0.3, 0.04, 0.05), (0.3, 0.5, 0.05, 0.03)]
SEEDS = range(32)


@pytest.mark.parametrize(("amplitude", "decay", "tau", "sd"), START_UPS)
def test_start_up_transient_error_and_correlation(amplitude, decay, tau, sd):
    """Over 32 seeds: the window leaves out all but a negligible tail of the transient, and
    sem and correlation strain are within 20% of the exact ones.

    What is left of the transient after the window's start t0 shifts the mean by
    amplitude decay exp(-t0 / decay) / strain_steady, which stays below half the exact error
    for every seed; the mean lies within 3 errors of the truth for every seed.
    """
    n = 2500  # 50 strain units
    sem_ratio, corr_ratio = [], []
    for seed in SEEDS:
        strain, values, rho = start_up(seed, n, amplitude, decay, tau, sd)
        res = steady_state(strain, values, StopRule(1e-3, 1.0, 100.0))
        exact_sem = sd * np.sqrt(g_exact(rho) / res.n_samples)
        left = amplitude * decay * np.exp(-res.strain_transient / decay) / res.strain_steady
        assert left < 0.5 * exact_sem
        assert abs(res.mean - 1.0) < 3.0 * res.sem
        sem_ratio.append(res.sem / exact_sem)
        corr_ratio.append(res.correlation_strain / (g_exact(rho) * DGAMMA))
        assert res.n_samples == n - round(res.strain_transient / DGAMMA)
        assert res.strain_steady == pytest.approx(strain[-1] - res.strain_transient)
    assert np.mean(sem_ratio) == pytest.approx(1.0, abs=0.2)
    assert np.mean(corr_ratio) == pytest.approx(1.0, abs=0.2)


def test_detect_transient_of_a_step():
    """A series that jumps from 5 to 0 (plus white noise) at index 300: the window starts there."""
    rng = np.random.default_rng(5)
    values = np.where(np.arange(2000) < 300, 5.0, 0.0) + rng.normal(0.0, 0.1, 2000)
    assert detect_transient(values) == pytest.approx(300, abs=3)


def test_detect_transient_of_a_stationary_series_keeps_nearly_all():
    values = ar1(np.random.default_rng(8), 3000, 0.5, 1.0)
    assert detect_transient(values) < 0.1 * values.size


# --------------------------------------------------------------------------------------------
# Stop decisions
# --------------------------------------------------------------------------------------------

RULE = {"precision": 0.01, "strain_steady_min": 10.0, "strain_max": 100.0}


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("kind", ["trend", "random_walk"])
def test_unsettled_series_run_to_strain_max(kind, seed):
    """A linear trend and a random walk never converge: the run stops at strain_max."""
    n = 5001  # strain 0 .. 100
    strain = DGAMMA * np.arange(n)
    rng = np.random.default_rng(seed)
    if kind == "trend":
        values = 1.0 + 0.01 * strain + ar1(rng, n, 0.5, 0.05)
    else:
        values = 1.0 + np.cumsum(rng.normal(0.0, 0.01, n))
    result, k = first_stop(strain, values, every=200, **RULE)
    assert k == n
    assert (result.reason, result.converged, result.stop) == ("strain_max", False, True)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_slow_drift_never_converges(seed):
    """A 1% trend over the window under 1% white noise: the window moves on (its head stays
    off the rest), and the trend shows as a long correlation (few effective samples, no
    reliable error) or as a drift between the halves: the run goes on to strain_max."""
    strain = DGAMMA * np.arange(5001)
    values = 1.0 + 3e-4 * strain + np.random.default_rng(seed).normal(0.0, 0.01, strain.size)
    result = steady_state(strain, values, StopRule(**RULE))
    assert abs(result.drift_z) > DRIFT_Z_MAX or not result.reliable
    assert result.n_eff < 20 or abs(result.drift_z) > DRIFT_Z_MAX
    assert (result.reason, result.converged, result.stop) == ("strain_max", False, True)


def test_precision_waits_for_effective_samples():
    """A strongly correlated series (g = 60 samples) with noise far below the precision: its
    error meets the precision from the first check, but the run stops on precision only once
    the window holds MIN_EFFECTIVE_SAMPLES effective samples (about 20 x 60 samples, 24
    strain units here), and a run capped at 5 strain units stops at strain_max."""
    rho = 59.0 / 61.0
    strain = DGAMMA * np.arange(5001)
    values = 1.0 + ar1(np.random.default_rng(4), strain.size, rho, 0.002)
    capped = {"precision": 0.05, "strain_steady_min": 2.0, "strain_max": 5.0,
              "strain_transient_min": 1.0}
    result, k = first_stop(strain[:251], values[:251], every=25, **capped)
    assert result.sem <= capped["precision"] * abs(result.mean)
    assert result.n_eff < MIN_EFFECTIVE_SAMPLES
    assert (result.reason, result.reliable, k) == ("strain_max", False, 251)
    result, k = first_stop(strain, values, every=25, **{**capped, "strain_max": 100.0})
    assert (result.reason, result.reliable) == ("precision", True)
    assert result.n_eff >= MIN_EFFECTIVE_SAMPLES
    assert strain[k - 1] > 15.0


def test_window_start_is_not_chosen_from_the_data():
    """With strain_transient_min set, the window starts there whatever the series does (a
    start chosen where the error happens to be low biases it low, and cut an overshoot in one
    seed and not the other on the default campaign)."""
    strain = DGAMMA * np.arange(251)
    bump = 0.2 * np.exp(-(((strain - 1.2) / 0.5) ** 2))
    for seed in range(3):
        values = 1.0 + bump + ar1(np.random.default_rng(seed), strain.size, 0.8, 0.03)
        result = steady_state(strain, values, StopRule(0.05, 2.0, 5.0, strain_transient_min=1.0))
        assert result.strain_transient == pytest.approx(1.0)


def test_companions_share_the_statistical_inefficiency():
    """The stop rule's error of sigma_xy pooled with N1 and N2 is mean_errors' on the window,
    and differs from sigma_xy's alone."""
    strain = DGAMMA * np.arange(400)
    rng = np.random.default_rng(9)
    sigma = 1.0 + ar1(rng, strain.size, 0.9, 0.05)
    others = {"N1": 0.5 + ar1(rng, strain.size, 0.97, 0.05),
              "N2": -0.2 + ar1(rng, strain.size, 0.95, 0.05)}
    rule = {"precision": 0.05, "strain_steady_min": 2.0, "strain_max": 10.0,
            "strain_transient_min": 1.0}
    pooled = steady_state(strain, sigma, StopRule(**rule), companions=others)
    alone = steady_state(strain, sigma, StopRule(**rule))
    start = round(1.0 / DGAMMA)
    errors = steady.mean_errors({"sigma": sigma[start:]} | {k: v[start:] for k, v in
                                                            others.items()})
    assert pooled.sem == pytest.approx(errors["sigma"].sem, rel=1e-12)
    assert pooled.n_eff == pytest.approx(errors["N1"].n_eff, rel=1e-12)  # one g for the run
    assert alone.sem == pytest.approx(steady.mean_error(sigma[start:]).sem, rel=1e-12)
    assert pooled.sem != pytest.approx(alone.sem, rel=1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stationary_series_stops_on_precision(seed):
    """A start-up followed by stationary noise stops once the mean is known to 0.3%."""
    strain, values, rho = start_up(seed, 5001, 0.5, 0.4, 0.05, 0.05)
    rule = {**RULE, "precision": 0.003}
    result, k = first_stop(strain, values, every=50, **rule)
    assert (result.reason, result.converged) == ("precision", True)
    assert strain[k - 1] < 0.8 * rule["strain_max"]
    assert result.strain_steady >= rule["strain_steady_min"]
    assert result.sem <= rule["precision"] * abs(result.mean)
    assert abs(result.drift_z) <= DRIFT_Z_MAX
    assert abs(result.mean - 1.0) < 4.0 * result.sem
    # the window needed: sem = sd sqrt(g/n) <= precision * mean, to within the sem's scatter
    needed = g_exact(rho) * (0.05 / rule["precision"]) ** 2
    assert 0.6 * needed < result.n_samples < 1.6 * needed


def test_short_series_keeps_running():
    strain, values, _ = start_up(0, 200, 0.5, 0.4, 0.05, 0.05)  # 4 strain units
    result = steady_state(strain, values, StopRule(**RULE))
    assert (result.reason, result.stop, result.converged) == ("running", False, False)
    assert np.isfinite(result.sem) and result.strain_steady < RULE["strain_steady_min"]


@pytest.mark.parametrize("n", [0, 1, MIN_STOP_SAMPLES - 1])
def test_too_few_samples_is_not_an_error(n):
    strain = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(n)
    result = steady_state(strain, np.ones(n), StopRule(**RULE))
    assert (result.reason, result.stop, result.converged) == ("running", False, False)
    assert np.isnan(result.sem)
    at_max = steady_state(strain + 100.0, np.ones(n), StopRule(**RULE)) if n else None
    if at_max is not None:
        assert (at_max.reason, at_max.stop, at_max.converged) == ("strain_max", True, False)


def test_strain_max_reached_within_rounding():
    strain = np.linspace(0.0, 100.0 - 1e-12, 101)
    values = 1.0 + 0.01 * strain  # drifting: never converged
    result = steady_state(strain, values, StopRule(**RULE))
    assert (result.reason, result.stop) == ("strain_max", True)


def test_fixed_window_is_the_last_strain_units(rng):
    """strain_window=80 on a 100-strain run is the old steady_average(strain >= 20)."""
    strain = np.linspace(0.0, 100.0, 5001)
    values = 2.0 + ar1(rng, strain.size, 0.6, 0.1)
    result = steady_state(strain, values, StopRule(**RULE, strain_window=80.0))
    old = steady_average(strain, values, 20.0)
    assert result.strain_transient == pytest.approx(20.0)
    assert result.strain_steady == pytest.approx(80.0)
    assert result.n_samples == old.n_samples
    assert result.mean == pytest.approx(old.mean, rel=1e-12)
    assert result.sem == pytest.approx(old.sem, rel=0.3)  # g-based vs blocked error


@pytest.mark.parametrize("k", [16, 200, 1234, 3000])
def test_prefix_determinism(k):
    """The first k samples decide alike twice, and alike when read back in two pieces."""
    strain, values, _ = start_up(4, 3000, 0.5, 0.4, 0.05, 0.05)
    first = steady_state(strain[:k], values[:k], StopRule(**RULE))
    again = steady_state(strain[:k].copy(), values[:k].copy(), StopRule(**RULE))
    half = k // 2
    resumed = steady_state(
        np.concatenate([strain[:half], strain[half:k]]),
        np.concatenate([values[:half], values[half:k]]),
        StopRule(**RULE),
    )
    # repr round-trips floats exactly and shows NaN (which is unequal to itself) alike
    assert repr(first) == repr(again) == repr(resumed)
    if first.n_samples >= MIN_STOP_SAMPLES:
        assert first == again == resumed


# --------------------------------------------------------------------------------------------
# Stress drops
# --------------------------------------------------------------------------------------------


def saw_tooth(jitter: float) -> tuple[np.ndarray, list[int]]:
    """Elastic loading 1e-3 per step, drops at known steps; ``jitter``: relaxation noise.

    With jitter, every increment is perturbed uniformly by +-jitter and two elastic steps
    become small decreases of 5e-5, below the default threshold 0.1 G dgamma = 1e-4.
    """
    n = 400
    increments = np.full(n - 1, 1e-3)
    at = [40, 95, 96, 180, 305]
    increments[at] = -np.array([0.02, 0.005, 0.011, 0.03, 0.0015])
    if jitter:
        increments += np.random.default_rng(2).uniform(-jitter, jitter, n - 1)
        increments[[10, 200]] = -5e-5
    return 0.1 + np.concatenate([[0.0], np.cumsum(increments)]), at


@pytest.mark.parametrize("jitter", [0.0, 8e-5])
def test_stress_drops_of_a_saw_tooth(jitter):
    """Known drops are found with their sizes; jitter below 0.1 G dgamma is not a drop."""
    sigma, at = saw_tooth(jitter)
    drops = stress_drops(sigma)
    increments = np.diff(sigma)
    assert drops.indices == tuple(at)
    assert drops.count == len(at)
    np.testing.assert_allclose(drops.sizes, -increments[at], rtol=1e-12)
    assert drops.mean_size == pytest.approx(np.mean(-increments[at]))
    assert drops.max_size == pytest.approx(np.max(-increments[at]))
    assert drops.min_drop == pytest.approx(1e-4, rel=0.05)


def test_stress_drops_threshold():
    sigma, at = saw_tooth(0.0)
    big = stress_drops(sigma, min_drop=0.01)
    assert big.indices == (40, 96, 180)
    none = stress_drops(sigma, min_drop=1.0)
    assert none.count == 0 and none.sizes == () and np.isnan(none.mean_size)


# --------------------------------------------------------------------------------------------
# Bad arguments
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"precision": 0.0}, "precision"),
        ({"precision": -0.01}, "precision"),
        ({"precision": float("nan")}, "precision"),
        ({"strain_steady_min": -1.0}, "strain_steady_min"),
        ({"strain_max": 0.0}, "strain_max"),
        ({"strain_steady_min": 200.0}, "strain_steady_min"),
        ({"strain_window": 0.0}, "strain_window"),
        ({"strain_window": float("inf")}, "strain_window"),
    ],
)
def test_bad_rule_arguments(change, name):
    strain = np.linspace(0.0, 10.0, 100)
    value = next(iter(change.values()))
    with pytest.raises(ValueError, match=f"^{re.escape(f'{name}={value!r}:')}"):
        steady_state(strain, np.ones(100), StopRule(**{**RULE, **change}))


def test_bad_arrays():
    strain = np.linspace(0.0, 10.0, 100)
    with pytest.raises(ValueError, match=re.escape("shapes {'strain': (100,), 'values': (99,)} "
                                                   "do not satisfy")):
        steady_state(strain, np.ones(99), StopRule(**RULE))
    backwards = strain.copy()
    backwards[50] = backwards[49]
    with pytest.raises(ValueError, match=r"strain\[50\]"):
        steady_state(backwards, np.ones(100), StopRule(**RULE))


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: statistical_inefficiency([1.0]), "len(values)"),
        (lambda: detect_transient([1.0]), "len(values)"),
        (lambda: detect_transient(np.ones(50), max_fraction=1.0), "max_fraction"),
        (lambda: detect_transient(np.ones(50), n_candidates=1), "n_candidates"),
        (lambda: stress_drops([1.0]), "len(sigma)"),
        (lambda: stress_drops([1.0, 0.5], min_drop=-1.0), "min_drop"),
        (lambda: stress_drops([1.0, 0.5, 0.2]), "min_drop"),
    ],
)
def test_bad_arguments_name_themselves(call, name):
    with pytest.raises(ValueError, match=f"^{re.escape(name)}="):
        call()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_window_never_includes_the_elastic_loading(seed):
    """Quasi-static start-up: a linear rise from 0 to the plateau over 5% of the series, then
    large noise; the window starts at or after the end of the rise, so its mean is unbiased."""
    rng = np.random.default_rng(seed)
    n, rise = 1000, 50
    strain = np.arange(n) * 1e-3
    values = np.minimum(np.arange(n) / rise, 1.0) + 0.4 * rng.standard_normal(n)
    assert stoprule.first_crossing(values) <= rise + 20
    result = steady_state(strain, values, StopRule(0.5, 0.1, 1.0))
    assert result.strain_transient >= strain[stoprule.first_crossing(values)]
    assert abs(result.mean - 1.0) < 3 * result.sem


def test_first_crossing_from_above_and_never():
    falling = np.array([5.0, 4.0, 3.0, 1.0, 0.9, 1.1, 1.0, 0.95, 1.0, 1.02])
    assert stoprule.first_crossing(falling) == 3
    assert stoprule.first_crossing(np.ones(10)) == 0
    assert stoprule.first_crossing(np.linspace(0.0, 1.0, 10)) == 5  # capped at half


def test_window_starts_no_earlier_than_strain_transient_min():
    """A slow creep up to the plateau under large noise: the detections may start the window
    early, strain_transient_min does not let them."""
    rng = np.random.default_rng(7)
    strain = np.arange(3000) * 1e-3
    values = np.minimum(1.0, 0.85 + 0.075 * strain) + 0.3 * rng.standard_normal(strain.size)
    free = steady_state(strain, values, StopRule(0.5, 0.5, 3.0))
    held = steady_state(strain, values, StopRule(0.5, 0.5, 3.0, strain_transient_min=2.0))
    assert held.strain_transient == pytest.approx(2.0, abs=1e-3)
    assert held.strain_transient >= free.strain_transient
    assert abs(held.mean - 1.0) < 3 * held.sem


def test_strain_transient_min_must_leave_room_for_the_window():
    with pytest.raises(ValueError, match=r"^strain_transient_min=1\.5: plus "
                       r"strain_steady_min=1\.0 must not exceed strain_max=2\.0$"):
        StopRule(0.1, 1.0, 2.0, strain_transient_min=1.5)


# --------------------------------------------------------------------------------------------
# The rule's settings
# --------------------------------------------------------------------------------------------


def test_stop_rule_round_trips_through_the_launcher_options():
    """The rule a config section makes is the rule the job reads back from its options."""
    import argparse

    section = {"precision": 0.05, "strain_steady_min": 2, "strain_max": 5,
               "strain_window": None, "strain_transient_min": 1.0, "strain_sample": 0.02}
    rule = StopRule.from_config(section, "shear")
    assert rule == StopRule(0.05, 2.0, 5.0, None, 1.0)
    parser = argparse.ArgumentParser()
    StopRule.add_arguments(parser)
    assert StopRule.from_args(parser.parse_args(rule.launcher_args())) == rule
    windowed = StopRule(0.1 + 0.2, 1.0, 10.0, strain_window=3.0)  # 0.30000000000000004
    assert StopRule.from_args(parser.parse_args(windowed.launcher_args())) == windowed
    assert windowed.attrs() == {"precision": 0.1 + 0.2, "strain_steady_min": 1.0,
                                "strain_max": 10.0, "strain_window": 3.0,
                                "strain_transient_min": 0.0}


@pytest.mark.parametrize(
    ("section", "fragments"),
    [
        ({"precision": 0.05, "strain_steady_min": 6, "strain_max": 5},
         ["config key 'shear.strain_steady_min' = 6.0", "must not exceed",
          "config key 'shear.strain_max' = 5.0"]),
        ({"precision": 0.05, "strain_steady_min": 2, "strain_max": 5, "strain_window": 5},
         ["config key 'shear.strain_window' = 5.0", "must be smaller than"]),
        ({"precision": -1, "strain_steady_min": 2, "strain_max": 5},
         ["config key 'shear.precision' = -1.0", "must be finite and > 0"]),
    ],
)
def test_stop_rule_from_config_names_the_config_keys(section, fragments):
    with pytest.raises(ValueError) as error:
        StopRule.from_config(section, "shear")
    for fragment in fragments:
        assert fragment in str(error.value)
