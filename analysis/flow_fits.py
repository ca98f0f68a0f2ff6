"""The fits of the flow curves: Herschel-Bulkley fits of each curve with its yield free and
held at the quasi-static value (fits_hb.csv), and the master curves of the curves of each law
reduced by their yield and modulus (fits_master.csv).

The choices of windows, weights and yields are stated in :mod:`analysis.tables`
("Statistical choices").
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from analysis.errors import FitError
from analysis.fits import FitResult, fit_herschel_bulkley, fit_master_curve
from analysis.tables import (
    CURVE_KEYS,
    FLOW_QUANTITIES,
    MIN_POINTS,
    QUASISTATIC_YIELD,
    fit_record,
    held_interval,
    phi_match_key,
    quantity_values,
    quasistatic_lookup,
    require_columns,
    statics_mean,
    zero_rate_limit_applies,
)

#: The parameters of a Herschel-Bulkley fit, in the table's column order.
PARAMS = ("yield", "k", "m")


# --------------------------------------------------------------------------------------------
# Herschel-Bulkley fits of the flow curves
# --------------------------------------------------------------------------------------------


#: The rate window of the flow fits: the highest eta_s gdot / G fitted, one for every quantity
#: or one per quantity of FLOW_QUANTITIES (a quantity left out, or None: every rate).
RateWindow = float | Mapping[str, float] | None


def window_of(rate_G_max: RateWindow, quantity: str, nearfield: str = "none",
              nearfield_rate_G_max: RateWindow = None) -> float | None:
    """The highest rate_G of ``quantity``'s fits under ``rate_G_max`` (None: every rate), or
    for a near-field series (``nearfield`` not ``"none"``) under ``nearfield_rate_G_max``
    where that is given."""
    if nearfield != "none" and nearfield_rate_G_max is not None:
        rate_G_max = nearfield_rate_G_max
    if isinstance(rate_G_max, Mapping):
        value = rate_G_max.get(quantity)
        return None if value is None else float(value)
    return None if rate_G_max is None else float(rate_G_max)


def _curve_points(group: pd.DataFrame, quantity: str, rate_G_max: float | None = None,
                  min_points: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(x, y, err, top) of the non-ordered, finite points of one curve with rate_G <=
    rate_G_max (all rates for None), sorted by rate; if fewer than ``min_points`` lie there,
    the ``min_points`` lowest rates instead. ``top``: the highest rate_G a fit of them
    covers (the window, or the highest rate taken when widened; NaN: every rate)."""
    usable = group[~group["ordered"].astype(bool)].sort_values("rate_Estar")
    x = usable["rate_Estar"].to_numpy(dtype=float)
    y = quantity_values(usable, quantity)
    err = quantity_values(usable, quantity, "_err")
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
    top = np.nan
    if rate_G_max is not None:
        rate_g = usable["rate_G"].to_numpy(dtype=float)
        inside = keep & ~(rate_g > rate_G_max)
        top = float(rate_G_max)
        if inside.sum() < min_points <= keep.sum():
            # the window holds too few rates: the lowest min_points instead
            inside = keep & (np.cumsum(keep) <= min_points)
            top = float(rate_g[inside].max())
        keep = inside
    return x[keep], y[keep], err[keep], top


def _check_rate_G_max(rate_G_max: RateWindow, frame: pd.DataFrame, what: str) -> None:
    if rate_G_max is None:
        return
    if isinstance(rate_G_max, Mapping):
        unknown = set(rate_G_max) - set(FLOW_QUANTITIES)
        if unknown:
            raise ValueError(f"rate_G_max: unknown quantities {sorted(unknown)}; allowed: "
                             f"{', '.join(FLOW_QUANTITIES)}")
        for quantity, value in rate_G_max.items():
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"rate_G_max[{quantity!r}]={value!r}: must be positive and "
                                 "finite, or None")
    elif not (np.isfinite(rate_G_max) and rate_G_max > 0):
        raise ValueError(f"rate_G_max={rate_G_max!r}: must be positive and finite, or None")
    require_columns(frame, ("rate_G",), what)


def _n_rate_cut(group: pd.DataFrame, top: float) -> int:
    """Rates of a curve above ``top`` (left out of its fits; NaN: none)."""
    if not np.isfinite(top):
        return 0
    return int(np.sum(group["rate_G"].to_numpy(dtype=float) > top))


def _all_positive(err: np.ndarray) -> bool:
    """Whether every error is finite and positive (the fit is weighted)."""
    return bool(np.all(np.isfinite(err) & (err > 0)))


def _weighted_fit(fit: Any, x: np.ndarray, y: np.ndarray, err: np.ndarray,
                  **kwargs: Any) -> FitResult:
    sigma = err if _all_positive(err) else None
    return fit(x, y, sigma, **kwargs)


def _require_points(x: np.ndarray, y: np.ndarray, min_points: int) -> None:
    """Raise FitError unless a curve has ``min_points`` points and as many positive values."""
    if x.size < min_points:
        raise FitError(f"{x.size} usable points (need {min_points})")
    if np.sum(y > 0) < min_points:
        raise FitError(f"{int(np.sum(y > 0))} positive values (need {min_points})")


def _held_fit(x: np.ndarray, y: np.ndarray, err: np.ndarray, held: pd.Series | None,
              quantity: str, min_points: int) -> dict[str, Any]:
    """Record of the Herschel-Bulkley fit of one curve with its yield held at the
    quasi-static value ``held`` (a quasistatic_mean row, None if there is none)."""
    column, sign = QUASISTATIC_YIELD[quantity]
    value = err_y = dof_y = np.nan
    if held is not None:
        value = sign * float(held[column])
        err_y = float(held[f"{column}_err"])
        dof_y = float(held.get(f"{column}_dof", np.inf))
    result = None
    reason = ""
    try:
        if not np.isfinite(value):
            raise FitError(f"no quasi-static {column} for this (law, phi)")
        _require_points(x, y, min_points)
        propagated = err_y if np.isfinite(err_y) else None
        result = _weighted_fit(fit_herschel_bulkley, x, y, err, yield_fixed=value,
                               yield_fixed_err=propagated)
        if propagated is None:
            reason = f"quasi-static {column}_err unknown: not propagated"
    except FitError as error:
        reason = str(error)
    record = fit_record(result, PARAMS, reason, stderr=True)
    lo, hi = held_interval(value, err_y, dof_y)
    record |= {"yield": value, "yield_lo": float(lo), "yield_hi": float(hi),
               "yield_stderr": err_y}
    return record


def fits_hb(
    flow_mean: pd.DataFrame,
    quasistatic_mean: pd.DataFrame | None = None,
    rate_G_max: RateWindow = None,
    min_points: int = MIN_POINTS,
    nearfield_rate_G_max: RateWindow = None,
) -> pd.DataFrame:
    """Herschel-Bulkley fits q = yield + k (eta_s gdot / E*)^m of each flow curve.

    Per (law, nearfield, mu, phi) and quantity q in sigma, N1, -N2, fitted to the seed means
    over rate_Estar, weighted by ``<q>_err`` (unweighted if any is missing; the intervals
    widened by the Birge ratio sqrt(chi2_red) where it exceeds 1), leaving out rates
    where a seed ordered and rates with rate_G = eta_s gdot / G above the quantity's
    ``rate_G_max`` (a curve with fewer than ``min_points`` rates there takes its
    ``min_points`` lowest, for the free and held fits alike):

    - ``yield_source="free"``: yield, k and m free (every curve);
    - ``yield_source="quasistatic"`` (only with ``quasistatic_mean``, and only for curves
      whose near-field drag vanishes at zero rate, see :func:`zero_rate_limit_applies`):
      the yield held at the quasi-static value of the same (law, phi) (sigma_y, N1_y or
      -N2_y), k and m fitted, the held value's standard error propagated into them
      (:func:`analysis.fits.fit_herschel_bulkley`); yield_lo, yield_hi are the held value's
      own 95% interval (:func:`held_interval`) and yield_stderr its standard error.

    Curves with fewer than ``min_points`` usable (finite) points or fewer than ``min_points``
    positive values (the model is positive; held fits, with one parameter less,
    ``min_points - 1``), whose fit fails, or (held fits) without a quasi-static value, get
    NaN parameters and a ``reason``; a parameter pinned at a bound is
    noted in ``reason`` with the values kept (module docstring).

    Parameters
    ----------
    flow_mean
        :func:`flow_mean`.
    quasistatic_mean
        :func:`quasistatic_mean`, or None for free fits only.
    rate_G_max
        Largest eta_s gdot / G fitted, one for all quantities or a mapping per quantity
        (:data:`RateWindow`); None keeps every rate.
    min_points
        Fewest usable points of a fit (free and held alike).
    nearfield_rate_G_max
        The same for the near-field series (nearfield not ``"none"``); None: ``rate_G_max``.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, phi, quantity, yield_source, yield, yield_lo, yield_hi, k, k_lo,
        k_hi, m, m_lo, m_hi, n_points, n_ordered (rates left out as ordered), n_rate_cut
        (rates left out above the window), rate_G_max (the window's top, widened where it
        held too few rates; NaN: none), chi2_red, weighted, reason,
        yield_stderr, k_stderr, m_stderr. Units: yield in E*, k in E* (eta_s/E*)^m. Rows sorted
        by curve and quantity, the free fit first.
    """
    require_columns(flow_mean, ("law", "nearfield", "mu", "phi", "rate_Estar", "ordered",
                                "sigma", "N1", "N2", "sigma_err", "N1_err", "N2_err"),
                    "flow_mean")
    _check_rate_G_max(rate_G_max, flow_mean, "flow_mean")
    _check_rate_G_max(nearfield_rate_G_max, flow_mean, "flow_mean")
    lookup = quasistatic_lookup(quasistatic_mean)
    rows = []
    for key, group in flow_mean.groupby(list(CURVE_KEYS), sort=True):
        curve = dict(zip(CURVE_KEYS, key, strict=True))
        n_ordered = int(group["ordered"].astype(bool).sum())
        held = lookup.get((str(curve["law"]), float(phi_match_key(curve["phi"]))))
        anchored = quasistatic_mean is not None and zero_rate_limit_applies(
            str(curve["nearfield"]), float(curve["mu"]))
        for quantity in FLOW_QUANTITIES:
            window = window_of(rate_G_max, quantity, str(curve["nearfield"]),
                               nearfield_rate_G_max)
            x, y, err, top = _curve_points(group, quantity, window, min_points)
            counts = {"n_ordered": n_ordered, "n_rate_cut": _n_rate_cut(group, top),
                      "rate_G_max": top}
            result = None
            reason = ""
            try:
                _require_points(x, y, min_points)
                result = _weighted_fit(fit_herschel_bulkley, x, y, err)
            except FitError as error:
                reason = str(error)
            row = curve | {"quantity": quantity, "yield_source": "free"}
            rows.append(row | fit_record(result, PARAMS, reason, stderr=True) | counts)
            if anchored:
                row = curve | {"quantity": quantity, "yield_source": "quasistatic"}
                # the held fit has one parameter less, so one point less will do
                rows.append(row | _held_fit(x, y, err, held, quantity, min_points - 1) | counts)
    columns = [*CURVE_KEYS, "quantity", "yield_source"]
    for name in PARAMS:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_ordered", "n_rate_cut", "rate_G_max", "chi2_red", "weighted",
                "reason"]
    columns += [f"{name}_stderr" for name in PARAMS]
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Master curves
# --------------------------------------------------------------------------------------------

#: Reduced-rate scalings of the master curves.
SCALINGS: tuple[str, ...] = ("G", "gamma_y")
#: Form of the master fits' collapse scatter (:func:`analysis.fits.fit_master_curve`): a
#: fraction of the curve, as the normalisations by sigma_y and G scatter it.
MASTER_SCATTER = "relative"


def _free_yields(fits_hb: pd.DataFrame | None) -> pd.DataFrame:
    """Resolved free-fit yield stresses of sigma: CURVE_KEYS, phi_key, sigma_y, sigma_y_err.

    Resolved: finite, positive, and with a 95% interval above zero (``yield_lo`` > 0).
    """
    if fits_hb is None or not {*CURVE_KEYS, "quantity", "yield"} <= set(fits_hb.columns):
        return pd.DataFrame(columns=["law", "nearfield", "mu", "sigma_y_free",
                                     "sigma_y_free_err", "phi_key"])
    rows = fits_hb[fits_hb["quantity"] == "sigma"]
    if "yield_source" in rows.columns:
        rows = rows[rows["yield_source"] == "free"]
    value = rows["yield"].to_numpy(dtype=float)
    lower = rows["yield_lo"].to_numpy(dtype=float) if "yield_lo" in rows.columns else value
    err = (rows["yield_stderr"].to_numpy(dtype=float) if "yield_stderr" in rows.columns
           else np.zeros(len(rows)))
    out = rows[list(CURVE_KEYS)].copy()
    out["sigma_y_free"] = value
    out["sigma_y_free_err"] = np.nan_to_num(err, nan=0.0)
    out = out[np.isfinite(value) & (value > 0) & (lower > 0)]
    out["phi_key"] = phi_match_key(out["phi"])
    return out.drop(columns="phi")


def master_data(
    flow_mean: pd.DataFrame,
    fits_hb: pd.DataFrame,
    statics: pd.DataFrame,
    scaling: str = "G",
    quasistatic_mean: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Flow curves in reduced units, in long format (one row per rate and quantity).

    With G the seed-mean modulus of (law, phi), sigma_y the yield stress of the curve and
    eta_s = E* = 1:

    - ``scaling="G"``: x = eta_s gdot / G;
    - ``scaling="gamma_y"``: x = eta_s gdot / (gamma_y^2 E*), gamma_y = sigma_y / G;
    - y = q / sigma_y for q in sigma, N1, -N2, with
      y_err = sqrt(q_err^2 + (q s_y / sigma_y)^2) / sigma_y, s_y the standard error of sigma_y,
      so that the uncertainty of the normalisation enters the master-curve weights (treated
      as independent between rates).

    sigma_y (``yield_source``): the quasi-static sigma_y of (law, phi) from
    ``quasistatic_mean`` (``"quasistatic"``, s_y = sigma_y_err) for curves whose near-field
    drag vanishes at zero rate (:func:`zero_rate_limit_applies`) when it is known and
    positive; otherwise the free Herschel-Bulkley yield of sigma of the curve (``"free"``,
    s_y = yield_stderr) if it is resolved (its 95% interval lies above zero). Curves without
    a G, or with neither yield stress, are left out, since dividing by an unresolved yield
    stress would put them anywhere.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, phi, rate_Estar, rate_G, G, sigma_y, sigma_y_err, gamma_y,
        yield_source, scaling, x, quantity, y, y_err, ordered.
    """
    if scaling not in SCALINGS:
        raise ValueError(f"scaling={scaling!r}: one of {SCALINGS}")
    columns = [*CURVE_KEYS, "rate_Estar", "rate_G", "G", "sigma_y", "sigma_y_err", "gamma_y",
               "yield_source", "scaling", "x", "quantity", "y", "y_err", "ordered"]
    moduli = statics_mean(statics)[["law", "phi", "G"]].copy()
    moduli["phi_key"] = phi_match_key(moduli["phi"])
    flow = flow_mean.copy()
    if "rate_G" not in flow.columns:
        flow["rate_G"] = np.nan
    flow["phi_key"] = phi_match_key(flow["phi"])
    merged = flow.merge(_free_yields(fits_hb), on=["law", "nearfield", "mu", "phi_key"],
                        how="left")
    lookup = quasistatic_lookup(quasistatic_mean)
    qs_value = np.full(len(merged), np.nan)
    qs_err = np.full(len(merged), np.nan)
    for i, (law, nearfield, mu, phi_key) in enumerate(zip(
            merged["law"], merged["nearfield"], merged["mu"], merged["phi_key"], strict=True)):
        held = lookup.get((str(law), float(phi_key)))
        if held is not None and zero_rate_limit_applies(str(nearfield), float(mu)):
            qs_value[i] = float(held["sigma_y"])
            qs_err[i] = float(held["sigma_y_err"])
    use_qs = np.isfinite(qs_value) & (qs_value > 0)
    free = merged["sigma_y_free"].to_numpy(dtype=float)
    merged["sigma_y"] = np.where(use_qs, qs_value, free)
    merged["sigma_y_err"] = np.nan_to_num(np.where(
        use_qs, qs_err, merged["sigma_y_free_err"].to_numpy(dtype=float)), nan=0.0)
    merged["yield_source"] = np.where(use_qs, "quasistatic", "free")
    merged = merged[np.isfinite(merged["sigma_y"]) & (merged["sigma_y"] > 0)]
    merged = merged.merge(moduli.drop(columns="phi"), on=["law", "phi_key"])
    merged = merged[np.isfinite(merged["G"]) & (merged["G"] > 0)]
    if merged.empty:
        return pd.DataFrame(columns=columns)
    merged["gamma_y"] = merged["sigma_y"] / merged["G"]
    if scaling == "G":
        merged["x"] = merged["rate_Estar"] / merged["G"]
    else:
        merged["x"] = merged["rate_Estar"] / merged["gamma_y"] ** 2
    merged["scaling"] = scaling
    parts = []
    for quantity in FLOW_QUANTITIES:
        part = merged[[c for c in columns if c in merged.columns]].copy()
        part["quantity"] = quantity
        sigma_y = merged["sigma_y"].to_numpy()
        value = quantity_values(merged, quantity)
        err = quantity_values(merged, quantity, "_err")
        relative_y = merged["sigma_y_err"].to_numpy() / sigma_y
        part["y"] = value / sigma_y
        part["y_err"] = np.sqrt(err**2 + (value * relative_y) ** 2) / sigma_y
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)[columns]
    return out.sort_values([*CURVE_KEYS, "quantity", "x"], kind="stable").reset_index(drop=True)


def _reduced_quasistatic_yield(lookup: dict[tuple, pd.Series], law: str, phis: np.ndarray,
                               quantity: str) -> tuple[float, float, float] | None:
    """Mean over ``phis`` of the quasi-static yield of ``quantity`` (N1 or -N2) in units of
    the quasi-static sigma_y, its standard error and the error's degrees of freedom; None
    unless every phi has one.

    Inverse-variance weighted, each value's error from those of both yields; the standard
    error of the mean is scaled up by the Birge ratio sqrt(chi2 / (n - 1)) where the values
    scatter beyond their errors (they may vary with phi), and then has n - 1 degrees of
    freedom (the scatter of n values sets it); otherwise the errors set it (inf: their own
    small-sample factors are included).
    """
    column, sign = QUASISTATIC_YIELD[quantity]
    values, errors = [], []
    for phi in phis:
        row = lookup.get((law, float(phi_match_key(phi))))
        if row is None:
            return None
        sigma_y = float(row["sigma_y"])
        value = sign * float(row[column]) / sigma_y
        error = np.hypot(float(row[f"{column}_err"]),
                         value * float(row["sigma_y_err"])) / sigma_y
        values.append(value)
        errors.append(error)
    values_arr, errors_arr = np.asarray(values), np.asarray(errors)
    if not (values_arr.size and np.all(np.isfinite(values_arr))
            and np.all(np.isfinite(errors_arr) & (errors_arr > 0))):
        return None
    weights = errors_arr**-2
    mean = float(np.sum(weights * values_arr) / np.sum(weights))
    stderr = float(np.sum(weights) ** -0.5)
    dof = np.inf
    if values_arr.size > 1:
        chi2_red = float(np.sum(weights * (values_arr - mean) ** 2)) / (values_arr.size - 1)
        if chi2_red > 1.0:
            stderr *= chi2_red**0.5
            dof = float(values_arr.size - 1)
    return mean, stderr, dof


def combined_source(sources: np.ndarray) -> str:
    """``"quasistatic"`` or ``"free"`` when every curve of a fit used it, else ``"mixed"``."""
    found = set(sources.tolist())
    return found.pop() if len(found) == 1 else "mixed"


def fits_master(
    flow_mean: pd.DataFrame,
    fits_hb: pd.DataFrame,
    statics: pd.DataFrame,
    quasistatic_mean: pd.DataFrame | None = None,
    rate_G_max: RateWindow = None,
    min_points: int = MIN_POINTS,
    scatter: str | None = MASTER_SCATTER,
    nearfield_rate_G_max: RateWindow = None,
) -> pd.DataFrame:
    """Master-curve fits over all phi of a (law, nearfield, mu), per scaling and quantity.

    q / sigma_y = yield + k x^m with x and sigma_y from :func:`master_data` (the quasi-static
    sigma_y where it applies and is known, else the resolved free-fit one). For sigma the
    offset ``yield`` is held at 1 (sigma/sigma_y -> 1 as gdot -> 0, exactly so with the
    quasi-static sigma_y). For N1 and -N2 of curves normalised by the quasi-static sigma_y it
    is held at the reduced quasi-static yield, the inverse-variance mean over the fit's phi
    of N1_y/sigma_y (-N2_y/sigma_y), its standard error (scaled by the Birge ratio where the
    values scatter beyond their errors) propagated into k and m and its 95% interval in
    yield_lo, yield_hi: left free, the offset went to its bound 0 in about half of these fits
    of the default campaign, whose normal stresses at the lowest rates are within a few
    errors of zero. Otherwise (free or mixed normalisations, no quasi-static yield at some
    phi) it is free. Points are weighted by sqrt(y_err^2 + (s f)^2), f the fitted curve, with
    the relative collapse scatter s fitted so that chi2_red = 1 (0 where y_err alone gives
    chi2_red <= 1;
    :func:`analysis.fits.fit_master_curve`): the curves of different phi scatter about one
    another far beyond their errors, and weighted by y_err alone the fit follows the few
    most precise points; ordered ones and those with
    rate_G = eta_s gdot / G above the quantity's ``rate_G_max`` are left out.

    Parameters
    ----------
    flow_mean, fits_hb, statics
        :func:`flow_mean`, :func:`fits_hb`, statics.csv (for G).
    quasistatic_mean
        :func:`quasistatic_mean`, or None (then every curve is normalised by its free fit).
    rate_G_max
        Largest eta_s gdot / G fitted, one for all quantities or a mapping per quantity
        (:data:`RateWindow`); None keeps every rate.
    min_points
        Fewest usable points of a fit.
    scatter
        Form of the collapse scatter (:data:`analysis.fits.SCATTER_FORMS`, default
        :data:`MASTER_SCATTER`), or None for weights by y_err alone (intervals then widened
        by the Birge ratio).
    nearfield_rate_G_max
        The same as ``rate_G_max`` for the near-field series; None: ``rate_G_max``.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, scaling, quantity, yield_source (``"quasistatic"``, ``"free"``,
        or ``"mixed"`` when the curves of one fit used different ones), yield, yield_lo,
        yield_hi (NaN interval for sigma's 1), k, k_lo, k_hi, m, m_lo, m_hi, n_points, n_phi,
        n_rate_cut, rate_G_max (NaN: none), chi2_red (with the scatter term: 1 where s > 0),
        weighted, reason, scatter (s, a fraction of the curve), chi2_red_errors (the fitted
        curve's reduced chi-square with y_err alone).
    """
    _check_rate_G_max(rate_G_max, flow_mean, "flow_mean")
    _check_rate_G_max(nearfield_rate_G_max, flow_mean, "flow_mean")
    rows = []
    keys = ["law", "nearfield", "mu"]
    lookup = quasistatic_lookup(quasistatic_mean)
    for scaling in SCALINGS:
        data = master_data(flow_mean, fits_hb, statics, scaling, quasistatic_mean)
        data = data[~data["ordered"].astype(bool)]
        for key, group in data.groupby([*keys, "quantity"], sort=True):
            quantity = key[-1]
            x = group["x"].to_numpy(dtype=float)
            y = group["y"].to_numpy(dtype=float)
            err = group["y_err"].to_numpy(dtype=float)
            keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
            window = window_of(rate_G_max, quantity, str(key[1]), nearfield_rate_G_max)
            fast = np.zeros(len(group), dtype=bool)
            if window is not None:
                fast = group["rate_G"].to_numpy(dtype=float) > window
            used = keep & ~fast
            x, y, err = x[used], y[used], err[used]
            held, held_err = (1.0, None) if quantity == "sigma" else (None, None)
            held_dof = np.inf
            if quantity != "sigma" and set(group["yield_source"]) == {"quasistatic"}:
                reduced = _reduced_quasistatic_yield(
                    lookup, key[0], np.unique(group["phi"].to_numpy()[used]), quantity)
                if reduced is not None:
                    held, held_err, held_dof = reduced
            result = None
            reason = ""
            try:
                _require_points(x, y, min_points)
                result = _weighted_fit(fit_master_curve, x, y, err, yield_fixed=held,
                                       yield_fixed_err=held_err,
                                       scatter=scatter if _all_positive(err) else None)
            except FitError as error:
                reason = str(error)
            record = fit_record(result, ("yield", "k", "m"), reason)
            record["scatter"] = result.scatter if result is not None else np.nan
            record["chi2_red_errors"] = result.chi2_red_errors if result is not None else np.nan
            if held_err is not None:  # the held value's 95% interval
                low, high = held_interval(held, held_err, held_dof)
                record |= {"yield": held, "yield_lo": float(low), "yield_hi": float(high)}
            row = dict(zip([*keys, "quantity"], key, strict=True)) | {"scaling": scaling}
            row["yield_source"] = combined_source(group["yield_source"].to_numpy())
            row |= record
            row["n_phi"] = int(np.unique(group["phi"].to_numpy()[used]).size)
            row["n_rate_cut"] = int(np.sum(fast))
            row["rate_G_max"] = np.nan if window is None else window
            rows.append(row)
    columns = [*keys, "scaling", "quantity", "yield_source"]
    for name in PARAMS:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_phi", "n_rate_cut", "rate_G_max", "chi2_red", "weighted",
                "reason", "scatter", "chi2_red_errors"]
    return pd.DataFrame(rows, columns=columns)
