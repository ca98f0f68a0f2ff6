"""The yield stress sigma_y by the quasi-static route against the dynamic route, per (law, phi).

    python bench/yield_cost.py [--measured config/config.yaml] [--root .]

Quasi-static route: the core-seconds of the quasi-static runs of a (law, phi) of the measured
campaign (the sum over seeds of their Snakemake benchmark wall seconds, one core per job), and
the error ``err`` of their seed mean (``sigma_y_err`` of tables/quasistatic_mean.csv).

Dynamic route to the same error: shear at the rate x* = eta_s gdot / G where the flow stress
is within ``err`` of sigma_y, from the Herschel-Bulkley fit anchored at the quasi-static yield
(tables/fits_hb.csv, nearfield "none", quantity "sigma", yield_source "quasistatic":
sigma = sigma_y + k (eta_s gdot / E*)^m, eta_s gdot / E* = x G, G the seed mean of
tables/statics.csv), so k (x* G)^m = err; then as many seeds as the quasi-static mean, each
run long enough that the seed mean of sigma has the standard error ``err``: after its
transient a steady strain tau r^2 sigma^2 / (n_seeds err^2), at least strain_steady_min,
with tau, r = std/|mean| and the transient of the measured plain runs at the lowest rate of
the (law, phi) (:func:`analysis.cost.stop_strain`), at the measured N. Cost per strain unit:
1 / (x* G dt) steps of N particles at the measured core-seconds per particle-step of those
runs, dt = min(dt_stiff, strain_step_max / (x* G)) (at these rates the stiffness step, taken as
that of the lowest measured rate, whose runs start from a stiffer structure: dt errs low).
The dynamic figure is LAMMPS loop time only; the quasi-static one includes each job's
start-up, so the ratio errs low.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from campaign_cost import (
    machine_line,
    measured_quasistatic_runs,
    measured_shear_runs,
    moduli_of,
    run_campaign_first,
)

from analysis.cost import (
    dynamic_rate_for_error,
    dynamic_yield_core_seconds,
    nearest_measured,
    shear_table,
    stiffness_step,
)

REPO = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measured", default=str(REPO / "config" / "config.yaml"))
    parser.add_argument("--root", default=str(REPO),
                        help="folder holding results/, logs/ and benchmarks/")
    args = parser.parse_args()
    measured = yaml.safe_load(open(args.measured))
    campaign = measured["campaign"]
    root = Path(args.root)
    results, logs, bench = (root / d / campaign for d in ("results", "logs", "benchmarks"))
    tables = results / "tables"
    needed = ("quasistatic_mean.csv", "fits_hb.csv", "statics.csv")
    missing = [name for name in needed if not (tables / name).is_file()]
    if missing:
        raise run_campaign_first(f"no tables {', '.join(missing)} under {tables}",
                                 args.measured, root)
    qs_mean = pd.read_csv(tables / "quasistatic_mean.csv")
    fits = pd.read_csv(tables / "fits_hb.csv")
    statics = pd.read_csv(tables / "statics.csv")
    moduli = moduli_of(results)
    sh = measured["shear"]
    runs = measured_shear_runs(results, logs, sh["strain_step_max"], moduli)
    shear = shear_table(runs)
    qs_runs = pd.DataFrame(measured_quasistatic_runs(results, logs, bench))
    if not runs or qs_runs.empty:
        raise run_campaign_first(f"no finished shear or quasi-static runs under {results}",
                                 args.measured, root)
    n = int(measured["n_particles"])

    print(f"{machine_line()}; measured: campaign {campaign!r} (results/{campaign}), N = {n}: "
          f"{len(qs_runs)} quasi-static runs (benchmark wall seconds), {len(runs)} shear runs "
          "(LAMMPS loop times, stop-rule statistics), tables quasistatic_mean, fits_hb "
          "(quasi-static-anchored sigma fits), statics")
    held = fits[(fits["nearfield"] == "none") & (fits["quantity"] == "sigma")
                & (fits["yield_source"] == "quasistatic")]
    G_mean = statics.groupby(["law", "phi"])["G"].mean()
    rows = []
    for row in qs_mean.itertuples(index=False):
        law, phi = row.law, float(row.phi)
        seeds = qs_runs[(qs_runs["law"] == law) & np.isclose(qs_runs["phi"], phi)]
        qs_core_s = float(seeds["seconds"].sum())
        fit = held[(held["law"] == law) & np.isclose(held["phi"], phi)]
        G = float(G_mean.loc[(law, phi)]) if (law, phi) in G_mean.index else np.nan
        k = m = np.nan
        note = "no anchored fit" if fit.empty else str(fit["reason"].fillna("").iloc[0])
        if not fit.empty:
            k, m = float(fit["k"].iloc[0]), float(fit["m"].iloc[0])
        err, sigma_y = float(row.sigma_y_err), float(row.sigma_y)
        x_star = dynamic_rate_for_error(k, m, G, err)
        plain = shear[(shear["law"] == law) & (shear["nearfield"] == "none")]
        low = nearest_measured(plain, law, "none", phi, float(plain["rate_G"].min()))
        dyn_s, strain = dynamic_yield_core_seconds(
            x_star, G, err, sigma_y + err, n, int(row.n_seeds), stiffness_step(low),
            float(low["core_s_per_particle_step"]), float(low["correlation_strain"]),
            float(low["rel_std"]), float(low["strain_transient"]), sh["strain_steady_min"],
            sh["strain_step_max"],
        )
        rows.append({
            "law": law, "phi": phi, "sigma_y": sigma_y, "err": err,
            "qs_core_s": qs_core_s, "x_star": x_star, "dynamic_core_s": dyn_s,
            "ratio": dyn_s / qs_core_s if qs_core_s > 0 else np.nan,
            "_k": k, "_m": m, "_G": G, "_strain": strain, "_x_low": float(low["rate_G"]),
            "_note": note,
        })
    table = pd.DataFrame(rows)
    main_cols = ["law", "phi", "sigma_y", "err", "qs_core_s", "x_star", "dynamic_core_s",
                 "ratio"]
    pd.set_option("display.width", 160)
    print(f"\nsigma_y by the two routes (core-seconds at N = {n}; ratio = dynamic / "
          "quasi-static):")
    print(table[main_cols].to_string(index=False, float_format=lambda x: f"{x:.3g}"))
    ok = table[np.isfinite(table["dynamic_core_s"])]
    print(f"\nsums over the {len(ok)} (law, phi) with both routes: quasi-static "
          f"{ok['qs_core_s'].sum():.4g} core-s, dynamic {ok['dynamic_core_s'].sum():.4g} core-s, "
          f"ratio {ok['dynamic_core_s'].sum() / ok['qs_core_s'].sum():.3g}; "
          f"all quasi-static runs {table['qs_core_s'].sum():.4g} core-s")
    if len(ok):
        print(f"ratio per (law, phi): median {ok['ratio'].median():.3g}, "
              f"min {ok['ratio'].min():.3g}, max {ok['ratio'].max():.3g}")
    print("\ndetails: HB fit k (E* (eta_s/E*)^m), m, G (E*), strain per dynamic seed run, "
          "lowest measured rate whose statistics were used, fit note")
    detail = table[["law", "phi", "_k", "_m", "_G", "_strain", "_x_low", "_note"]]
    detail.columns = ["law", "phi", "k", "m", "G", "strain_per_seed", "x_low", "note"]
    print(detail.to_string(index=False, float_format=lambda x: f"{x:.3g}"))


if __name__ == "__main__":
    main()
