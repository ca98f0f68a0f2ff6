"""A small synthetic campaign for the analysis tests.

It follows known laws, so that the tables and fits built from it can be
checked against the truth:

- G = G0 (phi - phi_c)^(n - 1/2), Z = 6 + Z0 (phi - phi_c)^0.5, eps = eps0 (phi - phi_c),
  with 2% scatter between seeds;
- sigma / sigma_y = 1 + K (gdot / G)^M with sigma_y = GAMMA_Y G, and likewise N1 and -N2 with
  their own offsets, 3% noise per seed;
- quasi-static (zero-rate) runs whose steady means are those offsets: sigma_y, N1_y =
  0.5 sigma_y, N2_y = -0.1 sigma_y (the curves' limits as gdot -> 0), 2% scatter between
  seeds and a 1% standard error of each run's own mean. EHD drag raises only the
  rate-dependent part of the curves (it vanishes at zero rate); sliding friction raises the
  whole curve, yield included (it does not vanish).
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
                    "G_stretch": 1.02 * G,  # no draw: the stream of the others stays
                    "Z": 5.5 + Z0 * (phi - PHI_C) ** 0.5,
                    "Z_no_rattlers": 6.0 + Z0 * (phi - PHI_C) ** 0.5 + 0.01 * rng.normal(),
                    "eps_mean": EPS0 * (phi - PHI_C) + 0.001 * rng.normal(),
                    "G_spread": 0.05 * G, "n_plastic_axes": 0,
                })
    return pd.DataFrame(rows)


#: Relative scatter of the quasi-static values between seeds, and each run's own error.
QS_SCATTER = 0.02
QS_RUN_ERR = 0.02  # the runs' own errors account for the scatter between seeds
#: Factor of the rate-dependent part of the curves with EHD drag.
EHD_FACTOR = 1.2


def true_hb(law: str, phi: float, quantity: str, nearfield: str = "none",
            mu: float = 0.0) -> tuple[float, float, float]:
    """(yield, k, m) of q = yield + k (eta_s gdot / E*)^m of a synthetic flow curve."""
    G = true_G(law, phi)
    sigma_y = GAMMA_Y * G
    offset, k, m = MASTER[quantity]
    scale_yield = 1.0 + mu if nearfield == "mu" else 1.0
    scale_rate = EHD_FACTOR if nearfield == "ehd" else scale_yield
    return scale_yield * sigma_y * offset, scale_rate * sigma_y * k / G**m, m


def _flow_rows(rng, law, nearfield, mu, phi, rates):
    G = true_G(law, phi)
    rows = []
    for rate in rates:
        for seed in SEEDS:
            values = {}
            for q in MASTER:
                yy, k, m = true_hb(law, phi, q, nearfield, mu)
                values[q] = yy + k * rate**m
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

    Power laws: nearfield none at every phi. Piecewise: none and ehd (rate-dependent part
    x 1.2) at every phi, and mu = 0.01, 0.1 (whole curve x (1 + mu)) at phi = 0.80. One curve
    (power3, phi = 0.90) has only three rates; at power1.5, phi = 0.70 the highest rate is
    ordered.
    """
    rng = np.random.default_rng(2)
    rows = []
    for law in LAWS:
        for phi in PHIS:
            rates = RATES[:3] if (law, phi) == ("power3", 0.90) else RATES
            rows += _flow_rows(rng, law, "none", 0.0, phi, rates)
            if law == "piecewise":
                rows += _flow_rows(rng, law, "ehd", 0.0, phi, RATES)
        if law == "piecewise":
            for mu in (0.01, 0.1):
                rows += _flow_rows(rng, law, "mu", mu, 0.80, RATES)
    frame = pd.DataFrame(rows)
    top = (frame["law"] == "power1.5") & (frame["phi"] == 0.70) & (
        frame["rate_Estar"] == max(RATES))
    frame.loc[top & (frame["seed"] == 1), "ordered"] = True
    return frame


def make_quasistatic(seeds=SEEDS, run_err: float = QS_RUN_ERR) -> pd.DataFrame:
    """quasistatic.csv of the synthetic campaign (4 laws x 5 phi x ``seeds``).

    sigma_y, N1_y and -N2_y scatter by QS_SCATTER (relative) around the zero-rate limits of
    the flow curves; ``*_err`` (each run's own standard error) is ``run_err`` times the value.
    """
    rng = np.random.default_rng(3)
    rows = []
    for law in LAWS:
        for phi in PHIS:
            for seed in seeds:
                row = {"law": law, "phi": phi, "seed": seed, "N": 1000}
                for q, column in (("sigma", "sigma_y"), ("N1", "N1_y"), ("-N2", "N2_y")):
                    sign = -1.0 if q == "-N2" else 1.0
                    value = true_hb(law, phi, q)[0] * (1 + QS_SCATTER * rng.normal())
                    row[column] = sign * value
                    row[f"{column}_err"] = run_err * value
                row |= {"dgamma": 1e-4, "strain_steady": 4.0, "strain_transient": 1.0,
                        "n_events": int(rng.integers(20, 60)), "mean_drop": 0.002,
                        "stop_reason": "strain", "relax": "sd"}
                rows.append(row)
    return pd.DataFrame(rows)
