"""Fits recover known parameters from seeded synthetic data, inside their 95% intervals."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from analysis.errors import FitError, TooFewPointsError
from analysis.fits import (
    EXPERIMENTAL_MICROGEL,
    FitResult,
    experimental_master_curve,
    fit_contacts,
    fit_herschel_bulkley,
    fit_master_curve,
    fit_overlap,
    fit_phi_power_law,
)


def assert_covers(result: FitResult, truth: dict[str, float]) -> None:
    for name, value in truth.items():
        lo, hi = result.interval(name)
        assert lo <= value <= hi, f"{name}={value} outside [{lo}, {hi}] of {result.model}"


# ------------------------------------------------------------------------------------------
# Herschel-Bulkley and master curves

HB_CASES = [
    # (yield, k, m, n_points, relative noise)
    (0.02, 0.5, 0.45, 8, 0.03),
    (0.02, 0.5, 0.45, 5, 0.03),
    (0.1, 2.0, 0.3, 6, 0.05),
    (0.005, 0.05, 0.8, 7, 0.02),
    (1e-4, 1e-3, 0.5, 5, 0.02),
]


@pytest.mark.parametrize(("yy", "k", "m", "n", "noise"), HB_CASES)
@pytest.mark.parametrize("weighted", [True, False])
def test_herschel_bulkley_recovers_parameters(rng, yy, k, m, n, noise, weighted):
    rate = np.logspace(-6, -1, n)
    y_true = yy + k * rate**m
    sd = noise * y_true
    y = y_true + rng.normal(0.0, sd)
    result = fit_herschel_bulkley(rate, y, sd if weighted else None)
    assert result.names == ("yield", "k", "m")
    assert result.n_points == n and result.weighted is weighted
    assert_covers(result, {"yield": yy, "k": k, "m": m})
    np.testing.assert_allclose(result.predict(rate), y_true, rtol=5 * noise)


def test_herschel_bulkley_interval_coverage():
    """Over 100 seeded replicas the intervals hold the truth at least ~95% of the time.

    With the standard deviations known exactly, intervals from the t distribution (n - p = 3
    degrees of freedom) are conservative, so coverage can exceed 95%.
    """
    rng = np.random.default_rng(11)
    rate = np.logspace(-5, -1, 6)
    truth = np.array([0.02, 0.5, 0.45])
    y_true = truth[0] + truth[1] * rate ** truth[2]
    sd = 0.04 * y_true
    hits = np.zeros(3)
    replicas = 100
    for _ in range(replicas):
        result = fit_herschel_bulkley(rate, y_true + rng.normal(0.0, sd), sd)
        hits += (result.ci95[:, 0] <= truth) & (truth <= result.ci95[:, 1])
    assert np.all(hits / replicas >= 0.9)


def test_herschel_bulkley_zero_yield_at_bound(rng):
    rate = np.logspace(-6, -1, 7)
    y = 0.3 * rate**0.8 * (1 + 0.02 * rng.normal(size=7))
    result = fit_herschel_bulkley(rate, y, 0.02 * 0.3 * rate**0.8)
    assert result.get("yield") >= 0.0
    assert_covers(result, {"yield": 0.0, "m": 0.8})


def test_herschel_bulkley_fixed_yield(rng):
    rate = np.logspace(-6, -1, 6)
    y_true = 0.02 + 0.5 * rate**0.45
    result = fit_herschel_bulkley(rate, y_true * (1 + 0.02 * rng.normal(size=6)),
                                  yield_fixed=0.02)
    assert result.names == ("k", "m") and result.fixed == {"yield": 0.02}
    assert result.get("yield") == 0.02
    assert_covers(result, {"k": 0.5, "m": 0.45})
    assert np.isnan(result.interval("yield")[0])


def test_herschel_bulkley_held_yield_error_is_propagated(rng):
    """Refits at the held yield +- its error widen the k and m intervals (cov + (D/2)(D/2)^T),
    and the intervals still hold the truth."""
    rate = np.logspace(-6, -1, 6)
    y_true = 0.02 + 0.5 * rate**0.45
    sd = 0.02 * y_true
    y = y_true + rng.normal(0.0, sd)
    exact = fit_herschel_bulkley(rate, y, sd, yield_fixed=0.02)
    assert fit_herschel_bulkley(rate, y, sd, yield_fixed=0.02, yield_fixed_err=0.0).cov == (
        pytest.approx(exact.cov))
    widths = [np.diff(exact.ci95, axis=1).ravel()]
    for err in (0.001, 0.004):
        held = fit_herschel_bulkley(rate, y, sd, yield_fixed=0.02, yield_fixed_err=err)
        assert held.fixed == {"yield": 0.02} and held.fixed_err == {"yield": err}
        assert held.as_dict()["yield_stderr"] == err
        np.testing.assert_allclose(held.params, exact.params)
        assert_covers(held, {"k": 0.5, "m": 0.45})
        widths.append(np.diff(held.ci95, axis=1).ravel())
    assert np.all(widths[1] > widths[0]) and np.all(widths[2] > widths[1])
    with pytest.raises(ValueError, match=r"^yield_fixed_err=0\.001: needs yield_fixed$"):
        fit_herschel_bulkley(rate, y, sd, yield_fixed_err=0.001)
    with pytest.raises(ValueError, match=r"^yield_fixed_err=nan: must be finite and >= 0$"):
        fit_herschel_bulkley(rate, y, sd, yield_fixed=0.02, yield_fixed_err=np.nan)


def test_parameters_at_bounds(rng):
    rate = np.logspace(-6, -1, 7)
    steep = 0.1 + 5.0 * rate**2.5  # m beyond its upper bound 2
    assert dict(fit_herschel_bulkley(rate, steep, 0.02 * steep).at_bound) == {"m": "upper"}
    below = 0.3 * rate**0.8 - 2e-6  # the unconstrained yield would be negative
    result = fit_herschel_bulkley(rate, below, 0.01 * np.abs(below) + 1e-7)
    assert dict(result.at_bound) == {"yield": "lower"}
    assert result.as_dict()["at_bound"] == "yield"
    y = 0.02 + 0.5 * rate**0.45
    assert not fit_herschel_bulkley(rate, y * (1 + 0.02 * rng.normal(size=7)), 0.02 * y).at_bound


@pytest.mark.parametrize(("offset", "k", "m"), [(1.0, 150.0, 0.45), (1.0, 40.0, 0.6)])
def test_master_curve_fixed_offset(rng, offset, k, m):
    x = np.logspace(-7, -2, 12)
    y_true = offset + k * x**m
    sd = 0.03 * y_true
    result = fit_master_curve(x, y_true + rng.normal(0.0, sd), sd, yield_fixed=1.0)
    assert result.names == ("k", "m")
    assert_covers(result, {"k": k, "m": m})


@pytest.mark.parametrize(("offset", "k", "m"), [(0.5, 20.0, 0.5), (2.0, 300.0, 0.4)])
def test_master_curve_free_offset(rng, offset, k, m):
    x = np.logspace(-7, -2, 10)
    y_true = offset + k * x**m
    sd = 0.03 * y_true
    result = fit_master_curve(x, y_true + rng.normal(0.0, sd), sd)
    assert_covers(result, {"yield": offset, "k": k, "m": m})


def test_experimental_master_curve():
    assert EXPERIMENTAL_MICROGEL == (1.0, 150.0, 0.45)
    np.testing.assert_allclose(experimental_master_curve(np.array([0.0, 1e-4])),
                               [1.0, 1.0 + 150.0 * 1e-4**0.45])


# ------------------------------------------------------------------------------------------
# fits versus phi


@pytest.mark.parametrize(("gamma", "G0"), [(1.0, 0.4), (2.5, 2.0), (4.5, 30.0)])
@pytest.mark.parametrize("fixed", [True, False])
def test_phi_power_law(rng, gamma, G0, fixed):
    phi = np.linspace(0.70, 0.90, 9)
    phi_c = 0.64
    y_true = G0 * (phi - phi_c) ** gamma
    sd = 0.01 * y_true
    y = y_true + rng.normal(0.0, sd)
    result = fit_phi_power_law(phi, y, sd, exponent=gamma if fixed else None)
    truth = {"prefactor": G0, "phi_c": phi_c} | ({} if fixed else {"exponent": gamma})
    assert_covers(result, truth)
    assert result.get("exponent") == (gamma if fixed else result.params[-1])


def test_phi_power_law_unweighted_few_points(rng):
    phi = np.array([0.70, 0.75, 0.80, 0.85, 0.90])
    y_true = 0.3 * (phi - 0.64) ** 1.0
    result = fit_phi_power_law(phi, y_true * (1 + 0.01 * rng.normal(size=5)), exponent=1.0)
    assert_covers(result, {"prefactor": 0.3, "phi_c": 0.64})


@pytest.mark.parametrize(("Z_c", "Z0", "zeta"), [(6.0, 8.0, 0.5), (6.0, 5.0, 0.7)])
def test_contacts_fixed_Zc(rng, Z_c, Z0, zeta):
    phi = np.linspace(0.70, 0.90, 7)
    Z_true = Z_c + Z0 * (phi - 0.64) ** zeta
    sd = np.full(7, 0.03)
    result = fit_contacts(phi, Z_true + rng.normal(0.0, sd), sd, Z_c=Z_c)
    assert result.names == ("prefactor", "phi_c", "exponent")
    assert_covers(result, {"prefactor": Z0, "phi_c": 0.64, "exponent": zeta})


def test_contacts_free_Zc(rng):
    phi = np.linspace(0.66, 0.90, 13)
    Z_true = 6.0 + 8.0 * (phi - 0.64) ** 0.5
    sd = np.full(phi.size, 0.002)
    result = fit_contacts(phi, Z_true + rng.normal(0.0, sd), sd)
    assert result.names == ("Z_c", "prefactor", "phi_c", "exponent")
    assert_covers(result, {"Z_c": 6.0, "prefactor": 8.0, "phi_c": 0.64, "exponent": 0.5})


@pytest.mark.parametrize(("eps0", "phi_c"), [(0.5, 0.64), (1.2, 0.66)])
@pytest.mark.parametrize("weighted", [True, False])
def test_overlap(rng, eps0, phi_c, weighted):
    phi = np.linspace(0.70, 0.90, 6)
    sd = np.full(6, 0.002)
    eps = eps0 * (phi - phi_c) + rng.normal(0.0, sd)
    result = fit_overlap(phi, eps, sd if weighted else None)
    assert_covers(result, {"prefactor": eps0, "phi_c": phi_c})


# ------------------------------------------------------------------------------------------
# the result object and failures


def test_fit_result_is_frozen(rng):
    rate = np.logspace(-5, -1, 5)
    result = fit_herschel_bulkley(rate, 0.1 + rate**0.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.model = "other"  # type: ignore[misc]
    with pytest.raises(ValueError):
        result.params[0] = 1.0
    assert result.ci95.shape == (3, 2) and result.cov.shape == (3, 3)
    record = result.as_dict()
    assert {"yield", "yield_lo", "yield_hi", "k_stderr", "m", "n_points", "chi2_red"} <= set(
        record)
    with pytest.raises(KeyError):
        result.get("phi_c")


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda: fit_herschel_bulkley([1e-3, 1e-2, 1e-1], [1.0, 2.0, 3.0]), TooFewPointsError,
         "herschel_bulkley: 3 points for 3 free parameters (need at least 4)"),
        (lambda: fit_herschel_bulkley([1e-3, 1e-2, np.nan, 1.0], [1, 2, 3, 4]), ValueError,
         "rate has 1 non-finite value(s) at indices [2]"),
        (lambda: fit_herschel_bulkley([1e-3, 1e-2, 1e-1, 1.0], [1, 2, np.inf, 4]), ValueError,
         "y has 1 non-finite value(s) at indices [2]"),
        (lambda: fit_herschel_bulkley([0.0, 1e-2, 1e-1, 1.0], [1, 2, 3, 4]), ValueError,
         "rate=[0.0]: must be positive"),
        (lambda: fit_herschel_bulkley([1e-3, 1e-2, 1e-1, 1.0], [1, 2, 3, 4], [1, 0, 1, 1]),
         FitError, "sigma must be positive and finite; bad entries [0.0] at [1]"),
        (lambda: fit_herschel_bulkley([1e-3, 1e-2, 1e-1], [1, 2, 3, 4]), ValueError,
         "shapes {'rate': (3,), 'y': (4,)} do not satisfy: rate and y of shape (n,)"),
        (lambda: fit_master_curve([1e-3, 1e-2, 1e-1], [1, 2, 3], yield_fixed=1.0), None, ""),
        (lambda: fit_master_curve([1e-3, 1e-2, 1e-1], [1, 2, 3], yield_fixed=np.nan), ValueError,
         "yield_fixed=nan: must be finite"),
        (lambda: fit_phi_power_law([0.7, 0.8, 0.9], [0.1, 0.2, 0.3]), TooFewPointsError,
         "phi_power_law: 3 points for 3 free parameters (need at least 4)"),
        (lambda: fit_phi_power_law([0.7, 0.8, 0.9], [0.1, 0.2, 0.3], exponent=1.0,
                                   phi_c=0.95), FitError,
         "volume fractions [0.7, 0.8, 0.9] are not above phi_c = 0.95"),
        (lambda: fit_contacts([0.7, 0.75, 0.8, 0.85], [6.5, 7, 7.5, 8]), TooFewPointsError,
         "contacts: 4 points for 4 free parameters (need at least 5)"),
        (lambda: fit_overlap([0.7, 0.8, 0.9], [0.1, np.nan, 0.2]), ValueError,
         "y has 1 non-finite value(s) at indices [1]"),
        (lambda: fit_overlap([0.7, 0.8, 0.9], [0.1, 0.15, 0.2], phi_c=0.8), FitError,
         "volume fractions [0.7, 0.8] are not above phi_c = 0.8"),
    ],
)
def test_failures_raise_specific_errors(call, error, message):
    if error is None:
        assert call().n_points == 3  # two free parameters, three points: enough
        return
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        call()


def test_below_critical_error_carries_values():
    with pytest.raises(FitError, match=re.escape("volume fractions [0.7, 0.8] are not above "
                                                 "phi_c = 0.85")):
        fit_overlap([0.7, 0.8, 0.9], [0.1, 0.15, 0.2], phi_c=0.85)


# ------------------------------------------------------------------------------------------
# Errors that the points' scatter does not support


def test_birge_ratio_widens_the_intervals(rng):
    """Points scattering 3x beyond their stated errors: the intervals are those of the same fit
    with the errors scaled by sqrt(chi2_red) (where chi2_red = 1 exactly), the Birge ratio;
    points scattering less than their errors do not narrow them."""
    rate = np.logspace(-6, -1, 8)
    y_true = 0.02 + 0.5 * rate**0.45
    sd = 0.01 * y_true
    y = y_true + rng.normal(0.0, 3.0 * sd)
    loose = fit_herschel_bulkley(rate, y, sd)
    assert loose.chi2_red > 2.0 and loose.birge == pytest.approx(np.sqrt(loose.chi2_red))
    scaled = fit_herschel_bulkley(rate, y, sd * loose.birge)
    assert scaled.chi2_red == pytest.approx(1.0) and scaled.birge == pytest.approx(1.0)
    np.testing.assert_allclose(loose.params, scaled.params, rtol=1e-6)
    np.testing.assert_allclose(loose.ci95, scaled.ci95, rtol=1e-5)
    y_tight = y_true + rng.normal(0.0, 0.2 * sd)
    tight = fit_herschel_bulkley(rate, y_tight, sd)
    assert tight.chi2_red < 1.0 and tight.birge == 1.0
    narrowed = fit_herschel_bulkley(rate, y_tight, sd * np.sqrt(tight.chi2_red))
    assert np.all(np.diff(tight.ci95, axis=1) > np.diff(narrowed.ci95, axis=1))


@pytest.mark.parametrize("form", ["absolute", "relative"])
def test_master_curve_scatter_recovers_a_known_scatter(form):
    """Curves that collapse only to within a scatter (0.2 absolute, or 10% of the curve; 20x
    and 10x the points' errors at the lowest rates): over 60 synthetic data sets the fitted s
    averages the truth within 10%, chi2_red is 1, and the intervals of m hold the truth at
    least 90% of the time; without the scatter term chi2_red is in the hundreds (its
    intervals then rest on the Birge ratio)."""
    rng = np.random.default_rng(6)
    x = np.logspace(-5, -2, 24)
    y_true = 1.0 + 40.0 * x**0.5
    sd = 0.01 * y_true
    truth = 0.2 if form == "absolute" else 0.1
    extra = truth * (np.ones_like(y_true) if form == "absolute" else y_true)
    scatters, hits, hits_plain = [], 0, 0
    for _ in range(60):
        y = y_true + rng.normal(0.0, np.hypot(sd, extra))
        fit = fit_master_curve(x, y, sd, yield_fixed=1.0, scatter=form)
        assert fit.chi2_red == pytest.approx(1.0, rel=1e-6)
        assert fit.chi2_red_errors > 20.0 and fit.birge == pytest.approx(1.0)
        scatters.append(fit.scatter)
        low, high = fit.interval("m")
        hits += low <= 0.5 <= high
        plain = fit_master_curve(x, y, sd, yield_fixed=1.0)
        assert plain.scatter == 0.0 and plain.chi2_red > 20.0
        low, high = plain.interval("m")
        hits_plain += low <= 0.5 <= high
    assert np.mean(scatters) == pytest.approx(truth, rel=0.1)
    assert hits / 60 >= 0.9
    assert hits_plain / 60 >= 0.8  # the Birge ratio widens the fit without the term too
    # no scatter beyond the errors: none is added
    exact = fit_master_curve(x, y_true + 0.5 * rng.normal(0.0, sd), sd, yield_fixed=1.0,
                             scatter=form)
    assert exact.scatter == 0.0 and exact.chi2_red < 1.0


def test_master_curve_scatter_arguments():
    x = np.logspace(-5, -2, 6)
    with pytest.raises(ValueError, match=r"^scatter='relative': needs sigma$"):
        fit_master_curve(x, 1.0 + x, None, scatter="relative")
    with pytest.raises(ValueError, match=r"^scatter='both': one of \('absolute', 'relative'\)"):
        fit_master_curve(x, 1.0 + x, 0.1 + x, scatter="both")
