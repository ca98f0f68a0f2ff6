"""What a campaign costs: core-hours of its shear runs, from measured runs.

A shear run of N particles to strain S at rate gdot with time step dt takes
S / (gdot dt) steps; its cost is N times that times the measured wall time per
particle-step c. The time step of the overdamped scheme is set by the stiffness
of the contacts (an intensive property of a (law, phi)), so dt measured on a
small packing carries over to the paper-scale one, and at high rates by the
largest strain per step: dt = min(dt_stiff, strain_step_max / gdot).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from itertools import product
from typing import Any

import numpy as np
import pandas as pd


def cost_table(runs: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Seconds per particle-step and the stiffness time step per (law, phi).

    Parameters
    ----------
    runs
        One mapping per measured shear run with ``law``, ``phi``, ``rate_Estar``,
        ``dt`` (eta_s/E*), ``loop_seconds``, ``steps``, ``atoms``, ``procs`` and
        ``strain_step_max``.

    Returns
    -------
    pandas.DataFrame
        law, phi, dt_stiff (the median time step of the runs that the strain cap did
        not set), seconds_per_particle_step (median over all runs, core-seconds).
    """
    frame = pd.DataFrame(list(runs))
    frame["core_s_per_particle_step"] = (
        frame["loop_seconds"] * frame["procs"] / (frame["steps"] * frame["atoms"])
    )
    capped = np.isclose(frame["dt"] * frame["rate_Estar"], frame["strain_step_max"], rtol=1e-6)
    rows = []
    for (law, phi), group in frame.groupby(["law", "phi"]):
        free = group[~capped[group.index]]
        rows.append(
            {
                "law": law,
                "phi": phi,
                "dt_stiff": float(free["dt"].median()) if len(free) else np.nan,
                "core_s_per_particle_step": float(group["core_s_per_particle_step"].median()),
            }
        )
    return pd.DataFrame(rows)


def campaign_core_hours(
    costs: pd.DataFrame, config: Mapping[str, Any], moduli: Mapping[tuple[str, float], float]
) -> pd.DataFrame:
    """Core-hours of every (law, phi, rate) curve of a campaign config, all seeds.

    (law, phi) pairs not measured take the nearest measured phi of the same law.

    Parameters
    ----------
    costs
        :func:`cost_table` of measured runs.
    config
        The campaign's config (its shear and near-field sections, N, seeds).
    moduli
        G per (law, phi), to convert rates given in units of G.

    Returns
    -------
    pandas.DataFrame
        law, nearfield, phi, rate_Estar, steps, core_hours (over the seeds).
    """
    shear = config["shear"]
    n = config["n_particles"]
    seeds = len(config["seeds"])
    runs = [(law, "none", phi) for law, phi in product(config["laws"], config["phi"])]
    nf = config["nearfield"]
    runs += [(nf["law"], "ehd", phi) for phi in nf["ehd_phi"]]
    runs += [(nf["law"], f"mu{mu}", phi) for mu, phi in product(nf["mu"], nf["mu_phi"])]
    rows = []
    for law, nearfield, phi in runs:
        measured = costs[costs["law"] == law]
        nearest = measured.iloc[int(np.argmin(np.abs(measured["phi"].to_numpy() - phi)))]
        rates = shear.get("law_rates", {}).get(law, shear["rates"])
        for rate in rates:
            rate_estar = (
                rate * moduli[(law, float(nearest["phi"]))] if shear["rate_units"] == "G" else rate
            )
            dt = min(float(nearest["dt_stiff"]), shear.get("strain_step_max", 1e-3) / rate_estar)
            steps = shear["strain_total"] / (rate_estar * dt)
            seconds = steps * n * float(nearest["core_s_per_particle_step"]) * seeds
            rows.append(
                {
                    "law": law,
                    "nearfield": nearfield,
                    "phi": phi,
                    "rate_Estar": rate_estar,
                    "steps": steps,
                    "core_hours": seconds / 3600.0,
                }
            )
    return pd.DataFrame(rows)
