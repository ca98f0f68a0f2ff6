"""The campaign's per-point results: statics of one packing, steady state of one shear run.

Pure functions that combine the building blocks of :mod:`analysis.statics`,
:mod:`analysis.steady` and :mod:`analysis.structure` into the records (dicts)
that become the rows of the campaign's tables.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from analysis import grid
from analysis.elastic import ElasticConstants
from analysis.errors import TooFewPointsError
from analysis.io import Configuration, StaticsProtocol
from analysis.statics import (
    StretchModulus,
    combine_axes,
    contact_numbers,
    modulus_from_shear,
    modulus_from_stretch,
)
from analysis.steady import mean_errors, steady_stresses
from analysis.structure import is_ordered, layering_order


def even_part(
    delta: np.ndarray, energy: np.ndarray, energy0: float
) -> tuple[np.ndarray, np.ndarray]:
    """The even part of U(delta) - U(0) on delta > 0.

    A finite packing carries a residual anisotropic stress, which adds a term linear
    in delta to the energy of a stretch; (U(delta) + U(-delta))/2 - U(0) removes it
    (and every odd power), leaving (3/2) G V delta^2 + O(delta^4).

    Returns
    -------
    delta : ndarray, shape (k,)
        The positive stretches that were also applied with the opposite sign.
    du : ndarray, shape (k,)
        The even part of the energy change at those stretches (E* R^3).
    """
    delta = np.asarray(delta, dtype=float)
    energy = np.asarray(energy, dtype=float)
    positive = np.sort(delta[delta > 0])
    pairs = [
        (d, energy[delta == d][0], energy[np.isclose(delta, -d, rtol=1e-12, atol=0)])
        for d in positive
    ]
    kept = [(d, 0.5 * (up + down[0]) - energy0) for d, up, down in pairs if down.size]
    if not kept:
        return np.empty(0), np.empty(0)
    d, du = np.array(kept).T
    return d, du


#: Linear-response moduli of statics.csv: the volume-preserving stretches and simple shears.
STRETCH_MODES = ("x", "y", "z")
SHEAR_MODES = ("yz", "xz", "xy")


def statics_record(
    protocol: StaticsProtocol, contact_pairs: np.ndarray, rattler_contacts: int,
    elastic: ElasticConstants,
) -> dict[str, Any]:
    """Contacts, overlap, the linear-response moduli and the two protocols' moduli of one
    packing.

    Parameters
    ----------
    protocol
        The quasi-static stretch and shear of the packing (:func:`read_statics_protocol`).
    contact_pairs
        Shape (M, 2): ids of the contacting pairs of the reference state.
    rattler_contacts
        Particles with fewer contacts are rattlers.
    elastic
        The linear-response elastic constants of the reference state
        (:func:`analysis.elastic.elastic_constants`).

    Returns
    -------
    dict
        ``N``; ``G``, the isotropic (Voigt) average of the relaxed elastic constants, the
        modulus that scales the rates; ``G_lr_x``, ``G_lr_y``, ``G_lr_z`` and ``G_lr_yz``,
        ``G_lr_xz``, ``G_lr_xy``, its volume-preserving stretches and simple shears, with their
        means ``G_lr_stretch`` and ``G_lr_shear``; ``lambda_min`` (E* R), the lowest
        non-trivial Hessian eigenvalue, and ``lambda_tol``, its tolerance; the protocols:
        ``G_stretch`` (median over the axes of 2 dU / (3 delta^2 V)), ``G_spread``,
        ``n_plastic_axes``, ``G_x``, ``G_y``, ``G_z``, ``G_shear`` (d sigma_xy / d gamma),
        ``G_shear_stderr``; ``Z``, ``Z_no_rattlers``, ``n_rattlers``, ``eps_mean``; E*; and
        ``dt_stable_fphi1``, the stability bound of the overdamped time step at fphi = 1.
    """
    ids = np.arange(1, protocol.n_particles + 1)
    contacts = contact_numbers(contact_pairs, ids, min_contacts=rattler_contacts)
    per_axis = {}
    for axis, (delta, energy) in sorted(protocol.stretch.items()):
        d, du = even_part(delta, energy, protocol.energy0)
        try:
            per_axis[axis] = modulus_from_stretch(
                np.concatenate([[0.0], d]),
                np.concatenate([[0.0], du]),
                protocol.volume,
                cubic=False,
            )
        except TooFewPointsError:
            # the energy fell already at the smallest stretch: a plastic event (or an
            # unstable reference) along this axis, which leaves no elastic point
            per_axis[axis] = StretchModulus(np.nan, np.nan, np.nan, 0.0, 0, 0.0, plastic=True)
    combined = combine_axes(list(per_axis.values()))
    gamma, sigma_xy = protocol.shear
    shear = modulus_from_shear(
        np.concatenate([[0.0], gamma]), np.concatenate([[protocol.sigma_xy0], sigma_xy])
    )
    record: dict[str, Any] = {
        "N": protocol.n_particles,
        "G": elastic.G_iso,
        **{f"G_lr_{m}": float(g) for m, g in zip(STRETCH_MODES, elastic.stretch_moduli,
                                                 strict=True)},
        **{f"G_lr_{m}": float(g) for m, g in zip(SHEAR_MODES, elastic.shear_moduli,
                                                 strict=True)},
        "G_lr_stretch": float(np.mean(elastic.stretch_moduli)),
        "G_lr_shear": float(np.mean(elastic.shear_moduli)),
        "lambda_min": elastic.lambda_min,
        "lambda_tol": elastic.eigen_tolerance,
        "G_stretch": combined.G,
        "G_spread": combined.spread,
        "n_plastic_axes": combined.n_plastic,
    }
    record.update({f"G_{axis}": m.G for axis, m in per_axis.items()})
    record.update(
        {
            "G_shear": shear.G,
            "G_shear_stderr": shear.stderr,
            "Z": contacts.Z,
            "Z_no_rattlers": contacts.Z_no_rattlers,
            "n_rattlers": contacts.n_rattlers,
            "eps_mean": protocol.sum_eps / protocol.n_contacts if protocol.n_contacts else 0.0,
            "dt_stable_fphi1": protocol.dt_stable_fphi1,
        }
    )
    return record


def modulus_summary(records: list[dict[str, Any]]) -> dict[str, float]:
    """Mean and standard deviation over seeds of G (the modulus that sets the rates)."""
    g = np.array([r["G"] for r in records], dtype=float)
    return {"G": float(g.mean()), "G_std": float(g.std(ddof=1)) if g.size > 1 else 0.0}


def flow_record(
    frame: pd.DataFrame,
    attrs: dict[str, Any],
    final: Configuration,
    ordering_threshold: float,
) -> dict[str, Any]:
    """Steady stresses and ordering of one shear run.

    Parameters
    ----------
    frame, attrs
        The run's time series and attributes (:func:`analysis.io.read_timeseries`); the steady
        window starts at ``attrs["strain_transient"]``, where the launcher's stop rule put it.
        A rate set in units of E* is reported as eta_s gdot / G with the G of the run's plan
        (``attrs["G"]``, the modulus its time step came from; NaN without a plan).
    final
        Its end state, for the layering score.
    ordering_threshold
        Layering score above which the run counts as ordered.
    """
    steady = steady_stresses(frame, float(attrs["strain_transient"]), extra={"Z": "Z"})
    score = layering_order(final.positions, final.box)
    nearfield = str(attrs["nearfield"])
    rate_estar = float(attrs["rate_Estar"])
    # a rate set in units of G is that grid value exactly (rate_Estar was rounded from it); one
    # set in E* is rate_Estar
    rate_G = grid.rate_g(float(attrs["rate"]), float(attrs.get("G", np.nan)), attrs["rate_units"])
    return {
        "law": attrs["law"],
        "nearfield": "mu" if nearfield.startswith("mu") else nearfield,
        "mu": float(nearfield[2:]) if nearfield.startswith("mu") else 0.0,
        "phi": float(attrs["phi"]),
        "seed": int(attrs["seed"]),
        "rate_Estar": rate_estar,
        "rate_G": rate_G,
        **{k: v for k, v in steady.items()},
        "strain_transient": float(attrs["strain_transient"]),
        "stop_reason": str(attrs["stop_reason"]),
        "layering": score,
        "ordered": bool(is_ordered(score, ordering_threshold)),
    }


def quasistatic_record(frame: pd.DataFrame, attrs: dict[str, Any]) -> dict[str, Any]:
    """Yield stress and normal-stress differences of one quasi-static run.

    The means are over the steady window ``strain >= attrs["strain_transient"]`` of the
    per-step series (after each step's relaxation): sigma_y = <sigma_xy>, N1_y =
    <sigma_xx - sigma_yy>, N2_y = <sigma_yy - sigma_zz>, each with the error of its mean
    (``_err``, the stop rule's and the shear tables' estimator, small-sample factor
    included, the three stresses pooled,
    :func:`analysis.steady.mean_errors`) and its effectively independent samples
    (``_neff``). Stresses in E*.
    """
    window = frame["strain"].to_numpy() >= float(attrs["strain_transient"])
    part = frame[window]
    series = {
        "sigma_y": part["sigma_xy"].to_numpy(dtype=float),
        "N1_y": (part["sigma_xx"] - part["sigma_yy"]).to_numpy(dtype=float),
        "N2_y": (part["sigma_yy"] - part["sigma_zz"]).to_numpy(dtype=float),
    }
    record: dict[str, Any] = {
        "law": attrs["law"],
        "phi": float(attrs["phi"]),
        "seed": int(attrs["seed"]),
        "N": int(attrs["n_particles"]),
    }
    if len(part) >= 2:
        for name, error in mean_errors(series).items():
            record |= {name: error.mean, f"{name}_err": error.sem, f"{name}_neff": error.n_eff}
    else:
        for name, values in series.items():
            record |= {name: float(values.mean()) if values.size else np.nan,
                       f"{name}_err": np.nan, f"{name}_neff": np.nan}
    strain = part["strain"].to_numpy()
    record |= {
        "dgamma": float(attrs["dgamma"]),
        "strain_steady": float(strain[-1] - strain[0]) if strain.size else 0.0,
        "strain_transient": float(attrs["strain_transient"]),
        "strain_total": float(frame["strain"].iloc[-1]),
        "n_events": int(attrs["n_events"]),
        "mean_drop": float(attrs["mean_drop"]),
        "stop_reason": str(attrs["stop_reason"]),
        "relax": str(attrs["relax"]),
    }
    return record
