"""The campaign tables: per-run records, seed means and the fits, as pandas DataFrames.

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
- Statics fits (:func:`fits_statics`) use every (phi, seed) point, so that the scatter between
  packings sets the intervals. G spans decades over phi, so G is fitted with relative weights
  (sigma proportional to G, covariance scaled by the residuals); Z and eps unweighted.
- Flow fits (:func:`fits_hb`, :func:`fits_master`) use the seed means weighted by ``_err`` as
  absolute standard deviations, their intervals widened by the Birge ratio sqrt(chi2_red)
  where it exceeds 1 (:mod:`analysis.fits`); the master fits add a collapse scatter to every
  point's error instead, fitted so that chi2_red = 1 (``scatter``); runs flagged ``ordered``
  are left out, and so are rates with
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
- Master curves (:func:`master_data`) are normalised by the quasi-static sigma_y of
  (law, phi) where the zero-rate limit applies and it is known, else by the free-fit sigma_y
  if that is resolved; a curve with neither is left out.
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

from analysis.errors import FitError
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


def _quasistatic_lookup(quasistatic_mean: pd.DataFrame | None) -> dict[tuple, pd.Series]:
    """(law, rounded phi) -> row of quasistatic_mean.csv; empty for None."""
    if quasistatic_mean is None or quasistatic_mean.empty:
        return {}
    require_columns(quasistatic_mean, ("law", "phi", "n_seeds", "sigma_y", "sigma_y_err",
                                       "N1_y", "N1_y_err", "N2_y", "N2_y_err"),
                    "quasistatic_mean")
    return {(str(r["law"]), float(_phi_key(r["phi"]))): r
            for _, r in quasistatic_mean.iterrows()}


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
    else the free one, else the mean overlap's (where it vanishes, linear in phi); a fit
    with a parameter pinned at a bound does not count (the piecewise law's free G fit runs
    to its largest exponent and a phi_c of 0.2). NaN if none succeeded."""
    for quantity in ("G_fixed", "G_free", "eps"):
        row = fits[(fits["law"] == law) & (fits["quantity"] == quantity)]
        if (len(row) and np.isfinite(row["phi_c"].iloc[0])
                and "at bound" not in str(row["reason"].iloc[0])):
            return float(row["phi_c"].iloc[0])
    return float("nan")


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
    record = _fit_record(result, _PARAMS_FLOW, reason, stderr=True)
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
    lookup = _quasistatic_lookup(quasistatic_mean)
    rows = []
    for key, group in flow_mean.groupby(list(CURVE_KEYS), sort=True):
        curve = dict(zip(CURVE_KEYS, key, strict=True))
        n_ordered = int(group["ordered"].astype(bool).sum())
        held = lookup.get((str(curve["law"]), float(_phi_key(curve["phi"]))))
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
            rows.append(row | _fit_record(result, _PARAMS_FLOW, reason, stderr=True) | counts)
            if anchored:
                row = curve | {"quantity": quantity, "yield_source": "quasistatic"}
                # the held fit has one parameter less, so one point less will do
                rows.append(row | _held_fit(x, y, err, held, quantity, min_points - 1) | counts)
    columns = [*CURVE_KEYS, "quantity", "yield_source"]
    for name in _PARAMS_FLOW:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_ordered", "n_rate_cut", "rate_G_max", "chi2_red", "weighted",
                "reason"]
    columns += [f"{name}_stderr" for name in _PARAMS_FLOW]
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
    out["phi_key"] = _phi_key(out["phi"])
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
    moduli["phi_key"] = _phi_key(moduli["phi"])
    flow = flow_mean.copy()
    if "rate_G" not in flow.columns:
        flow["rate_G"] = np.nan
    flow["phi_key"] = _phi_key(flow["phi"])
    merged = flow.merge(_free_yields(fits_hb), on=["law", "nearfield", "mu", "phi_key"],
                        how="left")
    lookup = _quasistatic_lookup(quasistatic_mean)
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
        row = lookup.get((law, float(_phi_key(phi))))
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
    lookup = _quasistatic_lookup(quasistatic_mean)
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
            record = _fit_record(result, ("yield", "k", "m"), reason)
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
    for name in _PARAMS_FLOW:
        columns += [name, f"{name}_lo", f"{name}_hi"]
    columns += ["n_points", "n_phi", "n_rate_cut", "rate_G_max", "chi2_red", "weighted",
                "reason", "scatter", "chi2_red_errors"]
    return pd.DataFrame(rows, columns=columns)
