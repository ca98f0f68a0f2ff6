"""The campaign tables: seed means, and what the fit tables share, as pandas DataFrames.

The fit tables are made in :mod:`analysis.statics_fits` (fits_statics.csv) and
:mod:`analysis.flow_fits` (fits_hb.csv, fits_master.csv); the statistical choices of all of
them are stated here once.

Pipeline (the workflow writes each table to CSV with :func:`analysis.io.write_table`; the
per-run rows come from :mod:`analysis.campaign`)::

    per-run results -> statics.csv, flow.csv, quasistatic.csv
                    -> flow_mean.csv, quasistatic_mean.csv
                    -> fits_statics.csv, fits_hb.csv -> fits_master.csv -> figures

Labels: ``law`` is ``"power1.5"``, ``"power3"``, ``"power5"`` (``power<n>``: f = (4/3) E* eps^n
Rc^2) or ``"piecewise"``; ``nearfield`` is ``"none"``, ``"ehd"`` or ``"mu"`` (Coulomb-like
friction, coefficient in the ``mu`` column, which is 0 otherwise). Units: R = 1, E* = 1,
eta_s = 1; stresses and moduli in E*, rates in E*/eta_s.

Statistical choices (documented here once):

- Seed means (:func:`flow_mean`, :func:`quasistatic_mean`, one helper
  :func:`seed_mean_error`): for q over the n seeds of a point, with s the standard deviation
  of the seeds' values (ddof=1) and e_i each run's own error of its steady mean (``_sem`` of
  flow.csv, ``_err`` of quasistatic.csv: :func:`analysis.steady.mean_error`, its
  small-sample Student factor included)::

      <q>_err = sqrt(max(s^2, mean(e_i^2)) / n)

  s^2 / n is the usual estimate of the variance of the mean (s^2 already contains the runs'
  own noise, so adding mean(e_i^2) as well would count it twice), but the variance of each
  seed's value is at least e_i^2, so mean(e_i^2) / n is a lower bound that protects against
  seeds agreeing by chance. One seed: e_1. Degrees of freedom (``<q>_dof``): n - 1 where the
  scatter sets the error (s^2 > mean(e_i^2): an estimate from n numbers, Student's t_{0.975,
  1} = 12.7 for two seeds), infinite where the runs' errors set it (each already carries its
  own Student factor for its effective samples, so a Welch-Satterthwaite dof over them would
  count the small-sample correction twice: the normal quantile). The 95% interval of a seed
  mean, e.g. the ``yield_lo``, ``yield_hi`` of a fit whose yield is held at a quasi-static
  value, is <q> +- t_{0.975, <q>_dof} <q>_err (:func:`held_interval`).
- Statics fits (:func:`analysis.statics_fits.fits_statics`) use every (phi, seed) point, so
  that the scatter between packings sets the intervals. G spans decades over phi, so G is
  fitted with relative weights (sigma proportional to G, covariance scaled by the
  residuals); Z and eps unweighted.
- Flow fits (:func:`analysis.flow_fits.fits_hb`, :func:`analysis.flow_fits.fits_master`) use
  the seed means weighted by ``_err`` as absolute standard deviations, their intervals
  widened by the Birge ratio sqrt(chi2_red) where it exceeds 1 (:mod:`analysis.fits`); the
  master fits add a collapse scatter to every point's error instead, fitted so that
  chi2_red = 1 (``scatter``); runs flagged ``ordered`` are left out, and so are rates with
  rate_G = eta_s gdot / G above ``rate_G_max`` where one is given, one for every quantity or
  one per quantity (at high rates the stress saturates, the far-field drag acting on the
  non-affine motion only; sigma's Herschel-Bulkley exponent holds near the yield only).
- Yield values (``yield_source``): every curve gets a Herschel-Bulkley fit with its yield free
  (``"free"``); the curves whose near-field drag vanishes at zero rate (nearfield ``"none"``,
  ``"ehd"``, or sliding friction with mu = 0) also get one with the yield held at the
  quasi-static value of the same (law, phi) (``"quasistatic"``: sigma_y for sigma, N1_y for
  N1, -N2_y for -N2). Coulomb friction with mu > 0 persists at zero rate, so those curves
  keep only free fits. The held yield's standard error is propagated into k and m by
  refitting at the held value +- its error (:func:`analysis.fits.fit_herschel_bulkley`).
- Master curves (:func:`analysis.flow_fits.master_data`) are normalised by the quasi-static
  sigma_y of (law, phi) where the zero-rate limit applies and it is known, else by the
  free-fit sigma_y if that is resolved; a curve with neither is left out.
- A fit that cannot be made is recorded with NaN values and a ``reason``; ``reason`` is ""
  for a successful fit. A fit with a parameter pinned at a bound of the model keeps its
  values and gets the reason ``"at bound: m = 2 (upper)"`` (:data:`AT_BOUND`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from analysis.fits import (
    FitResult,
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
#: Fewest points of a free Herschel-Bulkley or master-curve fit (three parameters + 1); a
#: fit with its yield held has one parameter less and takes one point less.
MIN_POINTS = 4
#: Columns of quasistatic.csv (one row per law, phi, seed; zero-rate, athermal shear).
QUASISTATIC_COLUMNS: tuple[str, ...] = (
    "law", "phi", "seed", "N", "sigma_y", "sigma_y_err", "N1_y", "N1_y_err", "N2_y",
    "N2_y_err", "dgamma", "strain_steady", "strain_transient", "n_events", "mean_drop",
    "stop_reason", "relax",
)
#: Columns of quasistatic_mean.csv (one row per law, phi).
QUASISTATIC_MEAN_COLUMNS: tuple[str, ...] = (
    "law", "phi", "N", "n_seeds", "sigma_y", "sigma_y_err", "sigma_y_std", "N1_y", "N1_y_err",
    "N1_y_std", "N2_y", "N2_y_err", "N2_y_std", "dgamma", "strain_steady", "n_events",
    "sigma_y_dof", "N1_y_dof", "N2_y_dof",
)
#: Quasi-static columns held as the yield value of each fitted flow quantity, and the sign.
QUASISTATIC_YIELD: Mapping[str, tuple[str, float]] = MappingProxyType(
    {"sigma": ("sigma_y", 1.0), "N1": ("N1_y", 1.0), "-N2": ("N2_y", -1.0)}
)
#: Values of ``yield_source``.
YIELD_SOURCES: tuple[str, ...] = ("free", "quasistatic")
#: Start of the ``reason`` of a fit with a parameter pinned at a bound (values kept).
AT_BOUND = "at bound"

_LAW = re.compile(r"^power(\d+(?:\.\d+)?)$")


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def law_exponent(law: str) -> float | None:
    """The force exponent n of ``power<n>`` (``"power1.5"`` -> 1.5); None for ``piecewise``.

    Raises
    ------
    ValueError
        Any other label.
    """
    if law == "piecewise":
        return None
    match = _LAW.match(str(law))
    if match is None:
        raise ValueError(f"unknown force law {str(law)!r}: expected 'power<n>' or 'piecewise'")
    return float(match.group(1))


def require_columns(frame: pd.DataFrame, columns: Iterable[str], what: str = "table") -> None:
    """Raise :class:`KeyError` unless ``frame`` has all ``columns``."""
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise KeyError(f"{what} lacks column(s) {missing}")


def quantity_values(frame: pd.DataFrame, quantity: str, suffix: str = "") -> np.ndarray:
    """Values of sigma, N1 or -N2 (sign applied to the value, not to _std/_err/_sem)."""
    if quantity.startswith("-"):
        column = quantity[1:] + suffix
        values = frame[column].to_numpy(dtype=float)
        return values if suffix else -values
    return frame[quantity + suffix].to_numpy(dtype=float)


def phi_match_key(phi: Any) -> Any:
    """phi rounded to 6 decimals, so that the phi of two tables match as keys."""
    return np.round(np.asarray(phi, dtype=float), 6)


def fit_record(result: FitResult | None, params: Sequence[str], reason: str,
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
    out["reason"] = reason or (_bound_note(result) if result is not None else "")
    return out


def _bound_note(result: FitResult) -> str:
    """``"at bound: m = 2 (upper)"`` for the parameters of ``result`` pinned at a bound."""
    if not result.at_bound:
        return ""
    parts = [f"{name} = {result.get(name):.3g} ({side})" for name, side in
             result.at_bound.items()]
    return f"{AT_BOUND}: " + ", ".join(parts)


def fit_usable(reason: Any) -> bool:
    """Whether a fit row has values to use: a successful fit (empty ``reason``) or one with a
    parameter pinned at a bound (reason starting with :data:`AT_BOUND`)."""
    text = "" if reason is None or (isinstance(reason, float) and np.isnan(reason)) else str(
        reason)
    return text == "" or text.startswith(AT_BOUND)


def zero_rate_limit_applies(nearfield: str, mu: float) -> bool:
    """Whether the near-field drag of a curve vanishes at zero rate, so that its yield values
    are the quasi-static ones: no drag, EHD, or sliding friction with mu = 0 (Coulomb
    friction with mu > 0 does not vanish at zero rate)."""
    if nearfield in ("none", "ehd"):
        return True
    return nearfield == "mu" and float(mu) == 0.0


def held_interval(value: Any, err: Any, dof: Any) -> tuple[np.ndarray, np.ndarray]:
    """95% interval value +- t_{0.975, dof} err of a seed mean.

    ``dof`` from :func:`seed_mean_error` (n_seeds - 1 where the seeds' scatter sets ``err``,
    infinite, the normal quantile, where the runs' own errors, their Student factors included,
    do). Arrays broadcast; NaN where ``err`` or ``dof`` is missing.
    """
    value = np.asarray(value, dtype=float)
    err = np.asarray(err, dtype=float)
    dof = np.asarray(dof, dtype=float)
    q = stats.t.ppf(0.975, np.where(dof > 0, dof, np.nan))  # dof = inf: the normal quantile
    return value - q * err, value + q * err


def seed_mean_error(values: np.ndarray, errors: np.ndarray) -> tuple[float, float, float, float]:
    """(mean, std, err, dof) of one quantity over seeds (module docstring).

    Parameters
    ----------
    values
        Shape (n,): each seed's value; NaN values are left out.
    errors
        Shape (n,): each run's own error of its value (Student factor included); NaN errors
        are left out of mean(e_i^2).

    Returns
    -------
    mean, std, err, dof : float
        The mean; the standard deviation (ddof=1, NaN for one seed); err =
        sqrt(max(s^2, mean(e_i^2)) / n) (e_1 for one seed); dof = n - 1 where s^2 sets err,
        inf where the runs' errors do (NaN when nothing is known).
    """
    values = np.asarray(values, dtype=float)
    errors = np.asarray(errors, dtype=float)
    finite = np.isfinite(values)
    values, errors = values[finite], errors[finite]
    n = values.size
    if n == 0:
        return np.nan, np.nan, np.nan, np.nan
    std = float(values.std(ddof=1)) if n > 1 else np.nan
    known = errors[np.isfinite(errors)]
    own = float(np.mean(known**2)) if known.size else np.nan
    if n == 1:
        return float(values[0]), std, float(np.sqrt(own)), np.inf if known.size else np.nan
    between = std**2
    if np.isfinite(own) and own >= between:
        return float(values.mean()), std, float(np.sqrt(own / n)), np.inf
    return float(values.mean()), std, float(np.sqrt(between / n)), float(n - 1)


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
    # the protocols' moduli beside the linear-response G where the table has them
    columns = ["G", *(c for c in ("G_stretch", "G_lr_stretch", "G_lr_shear") if c in statics),
               "G_shear", "Z", "Z_no_rattlers", "eps_mean"]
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
        of the mean, sqrt(max(s^2, mean(sem_i^2)) / n), see the module docstring), n_seeds,
        n_ordered, ordered (any seed ordered), strain_total (the smallest over seeds),
        sigma_dof, N1_dof, N2_dof (degrees of freedom of the errors: n - 1 where the scatter
        sets them, inf where the runs' errors do; :func:`seed_mean_error`).
    """
    require_columns(flow, FLOW_COLUMNS, "flow")
    keys = ["law", "nearfield", "mu", "phi", "rate_Estar"]
    rows = []
    for key, group in flow.groupby(keys, sort=True):
        row: dict[str, Any] = dict(zip(keys, key, strict=True))
        n = len(group)
        row["rate_G"] = float(group["rate_G"].mean())
        for q in ("sigma", "N1", "N2"):
            mean, std, err, dof = seed_mean_error(group[q].to_numpy(dtype=float),
                                                  group[f"{q}_sem"].to_numpy(dtype=float))
            row |= {q: mean, f"{q}_std": std, f"{q}_err": err, f"{q}_dof": dof}
        ordered = group["ordered"].astype(bool)
        row["n_seeds"] = n
        row["n_ordered"] = int(ordered.sum())
        row["ordered"] = bool(ordered.any())
        row["strain_total"] = float(group["strain_total"].min())
        rows.append(row)
    columns = keys + ["rate_G", "sigma", "N1", "N2", "sigma_std", "N1_std", "N2_std",
                      "sigma_err", "N1_err", "N2_err", "n_seeds", "n_ordered", "ordered",
                      "strain_total", "sigma_dof", "N1_dof", "N2_dof"]
    return pd.DataFrame(rows, columns=columns)


def quasistatic_mean(qs: pd.DataFrame) -> pd.DataFrame:
    """Mean over seeds of the quasi-static (zero-rate) shear results per (law, phi).

    Parameters
    ----------
    qs
        quasistatic.csv: one row per (law, phi, seed) with the steady means sigma_y, N1_y,
        N2_y (N2 = sigma_yy - sigma_zz) of a strain-controlled athermal quasi-static run and
        their standard errors ``_err`` (E*); see :data:`QUASISTATIC_COLUMNS`.

    Returns
    -------
    pandas.DataFrame
        :data:`QUASISTATIC_MEAN_COLUMNS`: law, phi, N, n_seeds (seeds with a finite sigma_y),
        for q in sigma_y, N1_y, N2_y: the mean, ``q_err`` (error of the mean,
        sqrt(max(s^2, mean(e_i^2)) / n), module docstring), ``q_std`` (ddof=1, NaN for one
        seed) and ``q_dof`` (its degrees of freedom, :func:`seed_mean_error`); dgamma (the
        largest strain step of the seeds), strain_steady (mean length of the steady windows),
        n_events (stress drops, summed over seeds). Stresses in E*.

    Raises
    ------
    KeyError
        A column the means need is missing.
    ValueError
        The seeds of a (law, phi) have different N.
    """
    require_columns(qs, ("law", "phi", "N", "sigma_y", "sigma_y_err", "N1_y", "N1_y_err",
                         "N2_y", "N2_y_err", "dgamma", "strain_steady", "n_events"),
                    "quasistatic")
    rows = []
    for (law, phi), group in qs.groupby(["law", "phi"], sort=True):
        sizes = np.unique(group["N"].to_numpy())
        if sizes.size != 1:
            raise ValueError(f"N of law={law}, phi={phi}={sizes.tolist()!r}: one system size "
                             "per seed mean")
        row: dict[str, Any] = {"law": law, "phi": phi, "N": int(sizes[0]),
                               "n_seeds": int(np.isfinite(group["sigma_y"].to_numpy(
                                   dtype=float)).sum())}
        for q in ("sigma_y", "N1_y", "N2_y"):
            mean, std, err, dof = seed_mean_error(group[q].to_numpy(dtype=float),
                                                  group[f"{q}_err"].to_numpy(dtype=float))
            row |= {q: mean, f"{q}_err": err, f"{q}_std": std, f"{q}_dof": dof}
        row["dgamma"] = float(group["dgamma"].max())
        row["strain_steady"] = float(group["strain_steady"].mean())
        row["n_events"] = int(np.nansum(group["n_events"].to_numpy(dtype=float)))
        rows.append(row)
    return pd.DataFrame(rows, columns=list(QUASISTATIC_MEAN_COLUMNS))


def quasistatic_lookup(quasistatic_mean: pd.DataFrame | None) -> dict[tuple, pd.Series]:
    """(law, rounded phi) -> row of quasistatic_mean.csv; empty for None."""
    if quasistatic_mean is None or quasistatic_mean.empty:
        return {}
    require_columns(quasistatic_mean, ("law", "phi", "n_seeds", "sigma_y", "sigma_y_err",
                                       "N1_y", "N1_y_err", "N2_y", "N2_y_err"),
                    "quasistatic_mean")
    return {(str(r["law"]), float(phi_match_key(r["phi"]))): r
            for _, r in quasistatic_mean.iterrows()}
