"""Core-hours of a campaign, extrapolated from the shear runs of a finished one.

    python bench/campaign_cost.py [--measured config/config.yaml] [--target config/paper.yaml]

Reads the LAMMPS logs of every shear run of the measured campaign (the time step
of each (law, phi) and the wall time per particle-step), and prints the cost of
the target campaign per law and in total.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
import yaml

from analysis.cost import campaign_core_hours, cost_table
from analysis.io import read_json, read_shear_log, read_timeseries

REPO = Path(__file__).resolve().parent.parent


def measured_runs(results: Path, logs: Path, strain_step_max: float) -> list[dict]:
    runs = []
    for log in sorted(logs.glob("shear/*/*/*/*/*/lammps.log")):
        law, nearfield, phi, rate, seed = (part.split("~")[1] for part in log.parts[-6:-1])
        series = results / log.relative_to(logs).parent / "stress.h5"
        if not series.exists():
            continue
        run = read_shear_log(log)
        _, attrs = read_timeseries(series)
        runs.append(
            {
                "law": law,
                "phi": float(phi),
                "rate_Estar": attrs["rate_Estar"],
                "dt": run.dt,
                "loop_seconds": run.loop_seconds,
                "steps": run.steps,
                "atoms": run.atoms,
                "procs": run.procs,
                "strain_step_max": strain_step_max,
            }
        )
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measured", default=str(REPO / "config" / "config.yaml"))
    parser.add_argument("--target", default=str(REPO / "config" / "paper.yaml"))
    args = parser.parse_args()
    measured = yaml.safe_load(open(args.measured))
    target = yaml.safe_load(open(args.target))
    campaign = measured["campaign"]
    results, logs = REPO / "results" / campaign, REPO / "logs" / campaign
    costs = cost_table(measured_runs(results, logs, measured["shear"].get("strain_step_max", 1e-3)))
    moduli = {
        (law, float(phi)): read_json(
            results / "statics" / f"law~{law}" / f"phi~{phi:g}" / "modulus.json"
        )["G"]
        for law, phi in costs[["law", "phi"]].itertuples(index=False)
    }
    pd.set_option("display.width", 120)
    print(f"measured: campaign {campaign!r}, N = {measured['n_particles']}, 1 core per run")
    print(costs.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    estimate = campaign_core_hours(costs, target, moduli)
    print(
        f"\ntarget: campaign {target['campaign']!r}, N = {target['n_particles']}, "
        f"{len(target['seeds'])} seeds, strain {target['shear']['strain_total']}"
    )
    per_law = estimate.groupby(["law", "nearfield"])["core_hours"].sum()
    print(per_law.to_string(float_format=lambda x: f"{x:.3g}"))
    n_runs = len(estimate) * len(target["seeds"])
    print(f"total: {estimate['core_hours'].sum():.3g} core-hours in {n_runs} shear runs")
    print("most expensive curves:")
    print(
        estimate.nlargest(5, "core_hours").to_string(index=False, float_format=lambda x: f"{x:.3g}")
    )


if __name__ == "__main__":
    main()
