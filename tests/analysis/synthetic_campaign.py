"""A small synthetic campaign for the analysis tests.

It follows known laws, so that the tables and fits built from it can be
checked against the truth:

- G = G0 (phi - phi_c)^(n - 1/2), Z = 6 + Z0 (phi - phi_c)^0.5, eps = eps0 (phi - phi_c),
  with 2% scatter between seeds;
- sigma / sigma_y = 1 + K (gdot / G)^M with sigma_y = GAMMA_Y G, and likewise N1 and -N2 with
  their own offsets, 3% noise per seed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

PHI_C = 0.64
PHIS = (0.70, 0.75, 0.80, 0.85, 0.90)
SEEDS = (1, 2, 3)
LAWS = {"power1.5": 1.5, "power3": 3.0, "power5": 5.0, "piecewise": 1.5}
G0 = {"power1.5": 0.4, "power3": 2.0, "power5": 30.0, "piecewise": 0.5}
Z0 = 8.0
EPS0 = 0.5
GAMMA_Y = 0.05
RATES = tuple(np.logspace(-7, -2, 6))
#: master curves: quantity -> (offset, K, M) in y = offset + K (gdot/G)^M
MASTER = {"sigma": (1.0, 150.0, 0.45), "N1": (0.5, 80.0, 0.5), "-N2": (0.1, 20.0, 0.5)}


def true_G(law: str, phi: float) -> float:
    return G0[law] * (phi - PHI_C) ** (LAWS[law] - 0.5)


def make_statics() -> pd.DataFrame:
    """statics.csv of the synthetic campaign (4 laws x 5 phi x 3 seeds)."""
    rng = np.random.default_rng(1)
    rows = []
    for law in LAWS:
        for phi in PHIS:
            for seed in SEEDS:
                G = true_G(law, phi) * (1 + 0.02 * rng.normal())
                rows.append({
                    "law": law, "phi": phi, "seed": seed, "N": 1000, "G": G,
                    "G_shear": G * (1 + 0.02 * rng.normal()),
                    "Z": 5.5 + Z0 * (phi - PHI_C) ** 0.5,
                    "Z_no_rattlers": 6.0 + Z0 * (phi - PHI_C) ** 0.5 + 0.01 * rng.normal(),
                    "eps_mean": EPS0 * (phi - PHI_C) + 0.001 * rng.normal(),
                    "G_spread": 0.05 * G, "n_plastic_axes": 0,
                })
    return pd.DataFrame(rows)


def _flow_rows(rng, law, nearfield, mu, phi, rates, scale=1.0):
    G = true_G(law, phi)
    sigma_y = GAMMA_Y * G
    rows = []
    for rate in rates:
        for seed in SEEDS:
            values = {}
            for q, (offset, k, m) in MASTER.items():
                values[q] = scale * sigma_y * (offset + k * (rate / G) ** m)
            noisy = {q: v * (1 + 0.03 * rng.normal()) for q, v in values.items()}
            rows.append({
                "law": law, "nearfield": nearfield, "mu": mu, "phi": phi, "seed": seed,
                "rate_Estar": rate, "rate_G": rate / G, "sigma": noisy["sigma"],
                "N1": noisy["N1"], "N2": -noisy["-N2"], "ordered": False,
                "sigma_sem": 0.01 * values["sigma"], "N1_sem": 0.01 * values["N1"],
                "N2_sem": 0.01 * values["-N2"], "strain_total": 100.0,
            })
    return rows


def make_flow() -> pd.DataFrame:
    """flow.csv of the synthetic campaign.

    Power laws: nearfield none at every phi. Piecewise: none and ehd (stresses x 1.2) at every
    phi, and mu = 0.01, 0.1 at phi = 0.80. One curve (power3, phi = 0.90) has only three rates;
    at power1.5, phi = 0.70 the highest rate is ordered.
    """
    rng = np.random.default_rng(2)
    rows = []
    for law in LAWS:
        for phi in PHIS:
            rates = RATES[:3] if (law, phi) == ("power3", 0.90) else RATES
            rows += _flow_rows(rng, law, "none", 0.0, phi, rates)
            if law == "piecewise":
                rows += _flow_rows(rng, law, "ehd", 0.0, phi, RATES, scale=1.2)
        if law == "piecewise":
            for mu in (0.01, 0.1):
                rows += _flow_rows(rng, law, "mu", mu, 0.80, RATES, scale=1 + mu)
    frame = pd.DataFrame(rows)
    top = (frame["law"] == "power1.5") & (frame["phi"] == 0.70) & (
        frame["rate_Estar"] == max(RATES))
    frame.loc[top & (frame["seed"] == 1), "ordered"] = True
    return frame
