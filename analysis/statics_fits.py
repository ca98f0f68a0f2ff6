"""The fits of the statics against phi (fits_statics.csv): G, Z and the mean overlap of
every (phi, seed) point against the distance to jamming, and the critical phi they give.

The choices of weights are stated in :mod:`analysis.tables` ("Statistical choices").
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.errors import FitError
from analysis.fits import FitResult, fit_contacts, fit_overlap, fit_phi_power_law
from analysis.tables import Z_ISOSTATIC, fit_record, law_exponent, require_columns

#: The parameters of a statics fit, in the table's column order.
PARAMS = ("phi_c", "exponent", "prefactor", "Z_c")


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
            row |= fit_record(result, PARAMS, reason)
            if quantity == "eps" and result is not None:
                row["exponent"] = 1.0
            row["exponent_fixed"] = quantity in ("G_fixed", "eps")
            row["n_phi"] = n_phi
            rows.append(row)
    columns = ["law", "quantity", "model"]
    for name in PARAMS:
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
