"""The campaign tables: per-run records, seed means and the fits, as pandas DataFrames.

Pipeline (the workflow writes each table to CSV with :func:`analysis.io.write_table`; the
per-run rows come from :mod:`analysis.campaign`)::

    per-run results -> statics.csv, flow.csv -> flow_mean.csv
                    -> fits_statics.csv, fits_hb.csv -> fits_master.csv -> figures

Labels: ``law`` is ``"power1.5"``, ``"power3"``, ``"power5"`` (``power<n>``: f = (4/3) E* eps^n
Rc^2) or ``"piecewise"``; ``nearfield`` is ``"none"``, ``"ehd"`` or ``"mu"`` (Coulomb-like
friction, coefficient in the ``mu`` column, which is 0 otherwise). Units: R = 1, E* = 1,
eta_s = 1; stresses and moduli in E*, rates in E*/eta_s.

Statistical choices (documented here once):

- Seed means (:func:`flow_mean`): mean and standard deviation (ddof=1) over seeds; the error of
  the mean used to weight the fits is ``<q>_err = <q>_std / sqrt(n_seeds)``, or, for a single
  seed (or seeds that agree exactly), the block-averaging standard error of the run(s)
  ``sqrt(mean(<q>_sem^2) / n_seeds)``.
- Statics fits (:func:`fits_statics`) use every (phi, seed) point, so that the scatter between
  packings sets the intervals. G spans decades over phi, so G is fitted with relative weights
  (sigma proportional to G, covariance scaled by the residuals); Z and eps unweighted.
- Flow fits (:func:`fits_hb`, :func:`fits_master`) use the seed means weighted by ``_err`` as
  absolute standard deviations; runs flagged ``ordered`` are left out.
- A fit that cannot be made is recorded with NaN values and a ``reason``; ``reason`` is ""
  for a successful fit.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from analysis.errors import FitError, InvalidValueError, MissingColumnsError, UnknownLawError
from analysis.fits import (
    FitResult,
    fit_contacts,
    fit_herschel_bulkley,
    fit_master_curve,
    fit_overlap,
    fit_phi_power_law,
)

#: Columns of statics.csv (one row per law, phi, seed).
STATICS_COLUMNS: tuple[str, ...] = (
    "law", "phi", "seed", "N", "G", "G_shear", "Z", "Z_no_rattlers", "eps_mean",
    "G_spread", "n_plastic_axes",
)
#: Columns of flow.csv (one row per law, nearfield, mu, phi, rate, seed).
FLOW_COLUMNS: tuple[str, ...] = (
    "law", "nearfield", "mu", "phi", "seed", "rate_Estar", "rate_G", "sigma", "N1", "N2",
    "ordered", "sigma_sem", "N1_sem", "N2_sem", "strain_total",
)
#: Flow quantities fitted, and the flow.csv column each comes from (-N2 is -1 x N2).
FLOW_QUANTITIES: tuple[str, ...] = ("sigma", "N1", "-N2")
#: Keys of a flow curve (one curve per key, points over rate_Estar).
CURVE_KEYS: tuple[str, ...] = ("law", "nearfield", "mu", "phi")
#: Isostatic contact number of frictionless spheres, Z_c of the ``Z_iso`` fit.
Z_ISOSTATIC = 6.0
#: Fewest points of a Herschel-Bulkley or master-curve fit (three parameters + 1).
MIN_POINTS = 4

_PARAMS_STATICS = ("phi_c", "exponent", "prefactor", "Z_c")
_PARAMS_FLOW = ("yield", "k", "m")
_LAW = re.compile(r"^power(\d+(?:\.\d+)?)$")


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def law_exponent(law: str) -> float | None:
    """The force exponent n of ``power<n>`` (``"power1.5"`` -> 1.5); None for ``piecewise``.

    Raises
    ------
    UnknownLawError
        Any other label.
    """
    if law == "piecewise":
        return None
    match = _LAW.match(str(law))
    if match is None:
        raise UnknownLawError(str(law))
    return float(match.group(1))


def require_columns(frame: pd.DataFrame, columns: Iterable[str], what: str = "table") -> None:
    """Raise :class:`MissingColumnsError` unless ``frame`` has all ``columns``."""
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise MissingColumnsError(missing, what)


def _quantity_values(frame: pd.DataFrame, quantity: str, suffix: str = "") -> np.ndarray:
    """Values of sigma, N1 or -N2 (sign applied to the value, not to _std/_err/_sem)."""
    if quantity.startswith("-"):
        column = quantity[1:] + suffix
        values = frame[column].to_numpy(dtype=float)
        return values if suffix else -values
    return frame[quantity + suffix].to_numpy(dtype=float)


def _phi_key(phi: Any) -> Any:
    return np.round(np.asarray(phi, dtype=float), 6)


def _fit_record(result: FitResult | None, params: Sequence[str], reason: str,
                stderr: bool = False) -> dict[str, Any]:
    """Flat columns ``p, p_lo, p_hi`` (and ``p_stderr``) for ``params``, plus n_points,
    chi2_red, weighted and reason."""
    out: dict[str, Any] = {}
    record = result.as_dict() if result is not None else {}
    suffixes = ("", "_lo", "_hi", "_stderr") if stderr else ("", "_lo", "_hi")
    for name in params:
        for suffix in suffixes:
            out[f"{name}{suffix}"] = record.get(f"{name}{suffix}", np.nan)
    out["n_points"] = result.n_points if result is not None else 0
    out["chi2_red"] = result.chi2_red if result is not None else np.nan
    out["weighted"] = bool(result.weighted) if result is not None else False
    out["reason"] = reason
    return out


# --------------------------------------------------------------------------------------------
# Means over seeds
# --------------------------------------------------------------------------------------------


def statics_mean(statics: pd.DataFrame) -> pd.DataFrame:
    """Mean over seeds of the statics per (law, phi).

    Returns
    -------
    pandas.DataFrame
        law, phi, n_seeds, and for G, G_shear, Z, Z_no_rattlers, eps_mean: the mean and
        ``_std`` (ddof=1, NaN for one seed).
    """
    require_columns(statics, ("law", "phi", "G", "G_shear", "Z", "Z_no_rattlers", "eps_mean"),
                    "statics")
    columns = ["G", "G_shear", "Z", "Z_no_rattlers", "eps_mean"]
    rows = []
    for (law, phi), group in statics.groupby(["law", "phi"], sort=True):
        row: dict[str, Any] = {"law": law, "phi": phi, "n_seeds": len(group)}
        for column in columns:
            values = group[column].to_numpy(dtype=float)
            values = values[np.isfinite(values)]
            row[column] = values.mean() if values.size else np.nan
            row[f"{column}_std"] = values.std(ddof=1) if values.size > 1 else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def flow_mean(flow: pd.DataFrame) -> pd.DataFrame:
    """Mean over seeds of the steady flow results per (law, nearfield, mu, phi, rate_Estar).

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, phi, rate_Estar, rate_G (mean), sigma, N1, N2 (means),
        sigma_std, N1_std, N2_std (ddof=1, NaN for one seed), sigma_err, N1_err, N2_err (error
        of the mean, see the module docstring), n_seeds, n_ordered, ordered (any seed ordered),
        strain_total (the smallest over seeds).
    """
    require_columns(flow, FLOW_COLUMNS, "flow")
    keys = ["law", "nearfield", "mu", "phi", "rate_Estar"]
    rows = []
    for key, group in flow.groupby(keys, sort=True):
        row: dict[str, Any] = dict(zip(keys, key, strict=True))
        n = len(group)
        row["rate_G"] = float(group["rate_G"].mean())
        for q in ("sigma", "N1", "N2"):
            values = group[q].to_numpy(dtype=float)
            sems = group[f"{q}_sem"].to_numpy(dtype=float)
            row[q] = float(values.mean())
            std = float(values.std(ddof=1)) if n > 1 else np.nan
            row[f"{q}_std"] = std
            if n > 1 and std > 0:
                row[f"{q}_err"] = std / np.sqrt(n)
            else:
                row[f"{q}_err"] = float(np.sqrt(np.mean(sems**2) / n))
        ordered = group["ordered"].astype(bool)
        row["n_seeds"] = n
        row["n_ordered"] = int(ordered.sum())
        row["ordered"] = bool(ordered.any())
        row["strain_total"] = float(group["strain_total"].min())
        rows.append(row)
    columns = keys + ["rate_G", "sigma", "N1", "N2", "sigma_std", "N1_std", "N2_std",
                      "sigma_err", "N1_err", "N2_err", "n_seeds", "n_ordered", "ordered",
                      "strain_total"]
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Fits of the statics versus phi
# --------------------------------------------------------------------------------------------


def _statics_fit(quantity: str, phi: np.ndarray, y: np.ndarray, n: float | None,
                 z_c: float) -> FitResult:
    if quantity == "G_fixed":
        if n is None:
            raise FitError("the piecewise law has no single exponent: only the free fit")
        return fit_phi_power_law(phi, y, np.abs(y), exponent=n - 0.5, absolute_sigma=False)
    if quantity == "G_free":
        return fit_phi_power_law(phi, y, np.abs(y), absolute_sigma=False)
    if quantity == "Z":
        return fit_contacts(phi, y)
    if quantity == "Z_iso":
        return fit_contacts(phi, y, Z_c=z_c)
    return fit_overlap(phi, y)


_STATICS_QUANTITIES: dict[str, tuple[str, int]] = {
    # quantity -> (statics column, least number of distinct phi)
    "G_fixed": ("G", 2),
    "G_free": ("G", 3),
    "Z": ("Z_no_rattlers", 4),
    "Z_iso": ("Z_no_rattlers", 3),
    "eps": ("eps_mean", 2),
}


def fits_statics(
    statics: pd.DataFrame,
    z_column: str = "Z_no_rattlers",
    z_c: float = Z_ISOSTATIC,
) -> pd.DataFrame:
    """Fits of the statics over phi, per law.

    Quantities (rows):

    - ``G_fixed``: G = prefactor (phi - phi_c)^(n - 1/2) (power laws only; for the piecewise
      law the row is NaN with a reason, as no single n applies);
    - ``G_free``: G = prefactor (phi - phi_c)^exponent;
    - ``Z``: Z - Z_c = prefactor (phi - phi_c)^exponent with Z_c free;
    - ``Z_iso``: the same with Z_c = ``z_c`` (6, isostatic) fixed;
    - ``eps``: eps_mean = prefactor (phi - phi_c), exponent 1.

    Parameters
    ----------
    statics
        statics.csv.
    z_column
        Contact number fitted (``Z_no_rattlers`` or ``Z``).
    z_c
        Z_c of the ``Z_iso`` fit.

    Returns
    -------
    pandas.DataFrame
        law, quantity, model, phi_c, phi_c_lo, phi_c_hi, exponent, exponent_lo, exponent_hi,
        prefactor, prefactor_lo, prefactor_hi, Z_c, Z_c_lo, Z_c_hi (NaN intervals for fixed
        parameters), exponent_fixed, n_points, n_phi, chi2_red, weighted, reason.
    """
    require_columns(statics, ("law", "phi", "G", z_column, "eps_mean"), "statics")
    rows = []
    models = {"G_fixed": "phi_power_law", "G_free": "phi_power_law", "Z": "contacts",
              "Z_iso": "contacts", "eps": "overlap"}
    for law, group in statics.groupby("law", sort=True):
        n = law_exponent(str(law))
        for quantity, (column, least_phi) in _STATICS_QUANTITIES.items():
            column = z_column if column == "Z_no_rattlers" else column
            data = group[["phi", column]].astype(float)
            data = data[np.isfinite(data[column])]
            phi = data["phi"].to_numpy()
            y = data[column].to_numpy()
            n_phi = int(np.unique(phi).size)
            result: FitResult | None = None
            reason = ""
            try:
                if n_phi < least_phi:
                    raise FitError(f"{n_phi} distinct phi (need {least_phi})")
                result = _statics_fit(quantity, phi, y, n, z_c)
            except FitError as error:
                reason = str(error)
            row = {"law": law, "quantity": quantity, "model": models[quantity]}
            row |= _fit_record(result, _PARAMS_STATICS, reason)
            if quantity == "eps" and result is not None:
                row["exponent"] = 1.0
            row["exponent_fixed"] = quantity in ("G_fixed", "eps")
            row["n_phi"] = n_phi
            rows.append(row)
    columns = ["law", "quantity", "model"]
    for name in _PARAMS_STATICS:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["exponent_fixed", "n_points", "n_phi", "chi2_red", "weighted", "reason"]
    return pd.DataFrame(rows, columns=columns)


def critical_phi(fits: pd.DataFrame, law: str) -> float:
    """phi_c of a law from :func:`fits_statics`: the fixed-exponent G fit if it succeeded,
    else the free one; NaN if neither did."""
    for quantity in ("G_fixed", "G_free"):
        row = fits[(fits["law"] == law) & (fits["quantity"] == quantity)]
        if len(row) and np.isfinite(row["phi_c"].iloc[0]):
            return float(row["phi_c"].iloc[0])
    return float("nan")


# --------------------------------------------------------------------------------------------
# Herschel-Bulkley fits of the flow curves
# --------------------------------------------------------------------------------------------


def _curve_points(group: pd.DataFrame, quantity: str) -> tuple[np.ndarray, ...]:
    """(x, y, err) of the non-ordered, finite points of one curve, sorted by rate."""
    usable = group[~group["ordered"].astype(bool)].sort_values("rate_Estar")
    x = usable["rate_Estar"].to_numpy(dtype=float)
    y = _quantity_values(usable, quantity)
    err = _quantity_values(usable, quantity, "_err")
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
    return x[keep], y[keep], err[keep]


def _weighted_fit(fit: Any, x: np.ndarray, y: np.ndarray, err: np.ndarray,
                  **kwargs: Any) -> FitResult:
    sigma = err if np.all(np.isfinite(err) & (err > 0)) else None
    return fit(x, y, sigma, **kwargs)


def _require_points(x: np.ndarray, y: np.ndarray, min_points: int) -> None:
    """Raise FitError unless a curve has ``min_points`` points and as many positive values."""
    if x.size < min_points:
        raise FitError(f"{x.size} usable points (need {min_points})")
    if np.sum(y > 0) < min_points:
        raise FitError(f"{int(np.sum(y > 0))} positive values (need {min_points})")


def fits_hb(flow_mean: pd.DataFrame, min_points: int = MIN_POINTS) -> pd.DataFrame:
    """Herschel-Bulkley fits q = yield + k (eta_s gdot / E*)^m of each flow curve.

    One row per (law, nearfield, mu, phi) and quantity q in sigma, N1, -N2, fitted to the seed
    means over rate_Estar, weighted by ``<q>_err`` (unweighted if any is missing), leaving out
    rates where a seed ordered. Curves with fewer than ``min_points`` usable (finite) points or
    fewer than ``min_points`` positive values (the model is positive), or whose fit fails, get
    NaN parameters and a ``reason``.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, phi, quantity, yield, yield_lo, yield_hi, k, k_lo, k_hi, m, m_lo,
        m_hi, n_points, n_ordered (rates left out), chi2_red, weighted, reason, yield_stderr,
        k_stderr, m_stderr. Units: yield in E*, k in E* (eta_s/E*)^m.
    """
    require_columns(flow_mean, ("law", "nearfield", "mu", "phi", "rate_Estar", "ordered",
                                "sigma", "N1", "N2", "sigma_err", "N1_err", "N2_err"),
                    "flow_mean")
    rows = []
    for key, group in flow_mean.groupby(list(CURVE_KEYS), sort=True):
        n_ordered = int(group["ordered"].astype(bool).sum())
        for quantity in FLOW_QUANTITIES:
            x, y, err = _curve_points(group, quantity)
            result = None
            reason = ""
            try:
                _require_points(x, y, min_points)
                result = _weighted_fit(fit_herschel_bulkley, x, y, err)
            except FitError as error:
                reason = str(error)
            row = dict(zip(CURVE_KEYS, key, strict=True)) | {"quantity": quantity}
            row |= _fit_record(result, _PARAMS_FLOW, reason, stderr=True)
            row["n_ordered"] = n_ordered
            rows.append(row)
    columns = [*CURVE_KEYS, "quantity"]
    for name in _PARAMS_FLOW:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_ordered", "chi2_red", "weighted", "reason"]
    columns += [f"{name}_stderr" for name in _PARAMS_FLOW]
    return pd.DataFrame(rows, columns=columns)


# --------------------------------------------------------------------------------------------
# Master curves
# --------------------------------------------------------------------------------------------

#: Reduced-rate scalings of the master curves.
SCALINGS: tuple[str, ...] = ("G", "gamma_y")


def master_data(
    flow_mean: pd.DataFrame,
    fits_hb: pd.DataFrame,
    statics: pd.DataFrame,
    scaling: str = "G",
) -> pd.DataFrame:
    """Flow curves in reduced units, in long format (one row per rate and quantity).

    With G the seed-mean modulus of (law, phi) and sigma_y the Herschel-Bulkley yield stress
    of sigma of (law, nearfield, mu, phi), and eta_s = E* = 1:

    - ``scaling="G"``: x = eta_s gdot / G;
    - ``scaling="gamma_y"``: x = eta_s gdot / (gamma_y^2 E*), gamma_y = sigma_y / G;
    - y = q / sigma_y for q in sigma, N1, -N2, with
      y_err = sqrt(q_err^2 + (q s_y / sigma_y)^2) / sigma_y, s_y the standard error of sigma_y
      (``yield_stderr`` of the Herschel-Bulkley fit), so that the uncertainty of the
      normalisation enters the master-curve weights (treated as independent between rates).

    Curves without a G, or whose sigma_y is not resolved (its 95% interval reaches down to
    zero or below: the rates do not reach the yield plateau), are left out, since dividing
    by an unresolved yield stress would put them anywhere.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, phi, rate_Estar, G, sigma_y, gamma_y, scaling, x, quantity, y,
        y_err, ordered.
    """
    if scaling not in SCALINGS:
        raise InvalidValueError("scaling", scaling, f"one of {SCALINGS}")
    columns = [*CURVE_KEYS, "rate_Estar", "G", "sigma_y", "gamma_y", "scaling", "x",
               "quantity", "y", "y_err", "ordered"]
    moduli = statics_mean(statics)[["law", "phi", "G"]].copy()
    moduli["phi_key"] = _phi_key(moduli["phi"])
    yield_err = "yield_stderr" if "yield_stderr" in fits_hb.columns else None
    lower = "yield_lo" if "yield_lo" in fits_hb.columns else "yield"
    picked = [*CURVE_KEYS, "yield"] + ([yield_err] if yield_err else [])
    picked += [lower] if lower not in picked else []
    yields = fits_hb[fits_hb["quantity"] == "sigma"][picked].copy()
    resolved = np.isfinite(yields["yield"]) & (yields["yield"] > 0) & (yields[lower] > 0)
    yields = yields[resolved].drop(columns=[lower] if lower != "yield" else [])
    yields = yields.rename(columns={"yield": "sigma_y", "yield_stderr": "sigma_y_err"})
    if yield_err is None:
        yields["sigma_y_err"] = 0.0
    yields["sigma_y_err"] = yields["sigma_y_err"].fillna(0.0)
    yields["phi_key"] = _phi_key(yields["phi"])
    flow = flow_mean.copy()
    flow["phi_key"] = _phi_key(flow["phi"])
    merged = flow.merge(yields.drop(columns="phi"), on=["law", "nearfield", "mu", "phi_key"])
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
        part = merged[[*CURVE_KEYS, "rate_Estar", "G", "sigma_y", "gamma_y", "scaling", "x",
                       "ordered"]].copy()
        part["quantity"] = quantity
        sigma_y = merged["sigma_y"].to_numpy()
        value = _quantity_values(merged, quantity)
        err = _quantity_values(merged, quantity, "_err")
        relative_y = merged["sigma_y_err"].to_numpy() / sigma_y
        part["y"] = value / sigma_y
        part["y_err"] = np.sqrt(err**2 + (value * relative_y) ** 2) / sigma_y
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)[columns]
    return out.sort_values([*CURVE_KEYS, "quantity", "x"], kind="stable").reset_index(drop=True)


def fits_master(
    flow_mean: pd.DataFrame,
    fits_hb: pd.DataFrame,
    statics: pd.DataFrame,
    min_points: int = MIN_POINTS,
) -> pd.DataFrame:
    """Master-curve fits over all phi of a (law, nearfield, mu), per scaling and quantity.

    q / sigma_y = yield + k x^m with x from :func:`master_data`; for sigma the offset ``yield``
    is fixed at 1 (sigma/sigma_y -> 1 as gdot -> 0), for N1 and -N2 it is free (the reduced
    normal-stress yield values N1y~, -N2y~). Points are weighted by y_err; ordered ones are
    left out.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, mu, scaling, quantity, yield, yield_lo, yield_hi (NaN intervals when
        fixed), k, k_lo, k_hi, m, m_lo, m_hi, n_points, n_phi, chi2_red, weighted, reason.
    """
    rows = []
    keys = ["law", "nearfield", "mu"]
    for scaling in SCALINGS:
        data = master_data(flow_mean, fits_hb, statics, scaling)
        data = data[~data["ordered"].astype(bool)]
        for key, group in data.groupby([*keys, "quantity"], sort=True):
            quantity = key[-1]
            x = group["x"].to_numpy(dtype=float)
            y = group["y"].to_numpy(dtype=float)
            err = group["y_err"].to_numpy(dtype=float)
            keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
            x, y, err = x[keep], y[keep], err[keep]
            result = None
            reason = ""
            try:
                _require_points(x, y, min_points)
                offset = 1.0 if quantity == "sigma" else None
                result = _weighted_fit(fit_master_curve, x, y, err, offset=offset)
            except FitError as error:
                reason = str(error)
            record = _fit_record(result, ("offset", "k", "m"), reason)
            for suffix in ("", "_lo", "_hi"):
                record[f"yield{suffix}"] = record.pop(f"offset{suffix}")
            row = dict(zip([*keys, "quantity"], key, strict=True)) | {"scaling": scaling}
            row |= record
            row["n_phi"] = int(np.unique(group["phi"].to_numpy()[keep]).size)
            rows.append(row)
    columns = [*keys, "scaling", "quantity"]
    for name in _PARAMS_FLOW:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_phi", "chi2_red", "weighted", "reason"]
    return pd.DataFrame(rows, columns=columns)
