"""Core-hours of a campaign, extrapolated from the shear and quasi-static runs of a finished one.

    python bench/campaign_cost.py [--measured config/config.yaml] [--target config/paper.yaml]
                                  [--root .] [--goal 2000]

Reads every shear run of the measured campaign (its LAMMPS log: time step and loop time per
particle-step; its HDF5 series: the stop rule's transient, correlation strain and the
relative spread of sigma_xy in the steady window) and every quasi-static run (its Snakemake
benchmark file: wall seconds; its series: relaxation iterations per step and the same stop-rule
statistics), and prints the target campaign's cost per law and stage, where the hours go
(per rate and quasi-static), the total and its upper bound (every run to strain_max), and what
some config knobs would change. The model is in the docstring of :mod:`analysis.cost`.
"""

from __future__ import annotations

import argparse
import copy
import os
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from analysis.cost import (
    campaign_core_hours,
    per_law_and_stage,
    quasistatic_core_hours,
    quasistatic_table,
    relative_std,
    shear_table,
    stop_strain,
    where_the_hours_go,
)
from analysis.drops import stress_drops
from analysis.io import read_json, read_shear_log, read_timeseries
from analysis.runtime import QS_ITERATIONS_N_EXPONENT
from analysis.stoprule import StopRule

REPO = Path(__file__).resolve().parent.parent
LOOP_PREFIX = "Loop time of "


def machine_line() -> str:
    """Date, host's cores and load average: the cost figures depend on them."""
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    cpu = platform.processor() or platform.machine()
    return f"date {now}; machine {cpu}, nproc {os.cpu_count()}, load average {load}"


def run_campaign_first(what: str, config_file: str, root: Path) -> SystemExit:
    """The exit of a script whose measured campaign has not run (or not finished) in ``root``:
    what is missing and the command that makes it."""
    directory = "" if root.resolve() == REPO else f" --directory {root}"
    return SystemExit(
        f"{what}: run the measured campaign first, from the repository:\n"
        f"  .venv/bin/snakemake --cores 2 --configfile {config_file}{directory}\n"
        "(for the default campaign, config/config.yaml: `make run`)"
    )


def _wildcards(parts: tuple[str, ...]) -> dict[str, str]:
    return dict(part.split("~", 1) for part in parts if "~" in part)


def moduli_of(results: Path) -> dict[tuple[str, float], float]:
    """G per (law, phi) from the statics' modulus.json files."""
    out = {}
    for path in sorted(results.glob("statics/law~*/phi~*/modulus.json")):
        w = _wildcards(path.parts[-3:-1])
        out[(w["law"], float(w["phi"]))] = float(read_json(path)["G"])
    return out


def measured_shear_runs(
    results: Path, logs: Path, strain_step_max: float, moduli: dict[tuple[str, float], float]
) -> list[dict[str, Any]]:
    """One record per finished shear run (log and series both present)."""
    runs = []
    for log in sorted(logs.glob("shear/*/*/*/*/*/lammps.log")):
        w = _wildcards(log.parts[-6:-1])
        series = results / log.relative_to(logs).parent / "stress.h5"
        if not series.exists():
            continue
        run = read_shear_log(log)
        frame, attrs = read_timeseries(series)
        law, phi = w["law"], float(w["phi"])
        if attrs.get("rate_units") == "G":
            rate_G = float(attrs["rate"])
        else:
            rate_G = float(attrs["rate_Estar"]) / moduli[(law, phi)]
        strain, sigma = frame["strain"].to_numpy(), frame["sigma_xy"].to_numpy()
        runs.append({
            "law": law, "nearfield": w["nearfield"], "phi": phi, "seed": int(w["seed"]),
            "rate_G": rate_G, "rate_Estar": float(attrs["rate_Estar"]),
            "n_particles": int(attrs.get("n_particles", run.atoms)),
            "dt": run.dt, "loop_seconds": run.loop_seconds, "steps": run.steps,
            "atoms": run.atoms, "procs": run.procs, "strain_step_max": strain_step_max,
            "dt_h5": float(attrs["dt"]),
            "strain_transient": float(attrs["strain_transient"]),
            "correlation_strain": float(attrs["steady_correlation_strain"]),
            "rel_std": relative_std(strain, sigma, float(attrs["strain_transient"])),
            "rel_sem": float(attrs["steady_sem"]) / abs(float(attrs["steady_mean"])),
            "strain_total": float(strain.max()), "stop_reason": attrs["stop_reason"],
            "integrator": str(attrs.get("integrator", "euler")),
            "steps_per_strain": float(attrs.get("steps_per_strain", np.nan)),
        })
    return runs


def _loop_seconds(log: Path) -> float:
    total = 0.0
    if log.exists():
        for line in log.read_text(errors="replace").splitlines():
            if line.startswith(LOOP_PREFIX):
                total += float(line[len(LOOP_PREFIX):].split()[0])
    return total


def measured_quasistatic_runs(results: Path, logs: Path, bench: Path) -> list[dict[str, Any]]:
    """One record per finished quasi-static run (series and benchmark file both present)."""
    runs = []
    for series in sorted(results.glob("quasistatic/law~*/phi~*/seed~*/stress.h5")):
        rel = series.parent.relative_to(results)
        tsv = bench / rel / "lammps.tsv"
        if not tsv.exists():
            continue
        w = _wildcards(series.parts[-4:-1])
        frame, attrs = read_timeseries(series)
        timing = pd.read_csv(tsv, sep="\t")
        strain, sigma = frame["strain"].to_numpy(), frame["sigma_xy"].to_numpy()
        # iterations of the steps that end in a stress drop (a plastic event) and of the rest
        iters = frame["iterations"].to_numpy()[1:]
        drop = np.zeros(iters.size, dtype=bool)
        if sigma.size > 2 and np.any(np.diff(sigma) > 0):
            drop[list(stress_drops(sigma).indices)] = True
        runs.append({
            "law": w["law"], "phi": float(w["phi"]), "seed": int(w["seed"]),
            "n_particles": int(attrs["n_particles"]), "seconds": float(timing["s"].iloc[0]),
            "cpu_seconds": float(timing["cpu_time"].iloc[0]),
            "loop_seconds": _loop_seconds(logs / rel / "lammps.log"),
            "iterations": int(frame["iterations"].sum()), "steps": len(frame) - 1,
            "dgamma": float(attrs["dgamma"]),
            "strain_transient": float(attrs["strain_transient"]),
            "correlation_strain": float(attrs["steady_correlation_strain"]),
            "rel_std": relative_std(strain, sigma, float(attrs["strain_transient"])),
            "rel_sem": float(attrs["steady_sem"]) / abs(float(attrs["steady_mean"])),
            "strain_total": float(strain.max()), "stop_reason": attrs["stop_reason"],
            "drop_fraction": float(drop.mean()) if drop.size else np.nan,
            "iterations_drop": float(iters[drop].mean()) if drop.any() else np.nan,
            "iterations_elastic": float(iters[~drop].mean()) if (~drop).any() else np.nan,
        })
    return runs


def fmt(x: float) -> str:
    return f"{x:.3g}"


#: Steps per strain unit of the adaptive step at N = 9600 over N = 200, power5 at phi = 0.70,
#: eta_s gdot / G = 1e-7 (bench/bench_lowrate.out): more particles, more plastic events at a
#: time for one global step to resolve (27,100 against 13,129 steps per strain unit; the
#: N = 9600 run's 0.02 strain units include the transient from its 1e-5 start, so it errs
#: high). Taken for the paper's N = 10,000.
ADAPTIVE_SIZE_FACTOR = 2.1


def estimate(shear: pd.DataFrame, qs: pd.DataFrame, target: dict, moduli: dict,
             upper: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    return (campaign_core_hours(shear, target, moduli, upper=upper,
                                adaptive_size_factor=ADAPTIVE_SIZE_FACTOR),
            quasistatic_core_hours(qs, target, upper=upper))


def total(parts: tuple[pd.DataFrame, pd.DataFrame]) -> float:
    return float(parts[0]["core_hours"].sum() + parts[1]["core_hours"].sum())


def knobs(target: dict) -> list[tuple[str, dict]]:
    """Variants of the target config (not written anywhere): what each knob would save."""
    out = []

    def variant(label: str, **changes: Any) -> None:
        cfg = copy.deepcopy(target)
        for path, value in changes.items():
            section, _, key = path.partition("__")
            if key:
                cfg[section][key] = value
            else:
                cfg[section] = value
        out.append((label, cfg))

    qs, sh = target["quasistatic"], target["shear"]
    for smax in (3, 2):
        if smax >= qs["strain_max"]:
            continue
        try:  # a strain_max the stop rule refuses (no room for its windows) is no knob
            StopRule.from_config({**qs, "strain_max": smax}, "quasistatic")
        except ValueError:
            continue
        variant(f"quasistatic.strain_max {qs['strain_max']} -> {smax}",
                quasistatic__strain_max=smax)
    variant(f"quasistatic.precision {qs['precision']} -> {2 * qs['precision']:g}",
            quasistatic__precision=2 * qs["precision"])
    variant(f"quasistatic.dgamma {qs['dgamma']:g} -> {2 * qs['dgamma']:g}",
            quasistatic__dgamma=2 * qs["dgamma"])
    rates = sorted(sh["rates"], reverse=True)
    if len(rates) > 1:
        variant(f"shear.rates without {rates[-1]:g}", shear__rates=rates[:-1])
    variant(f"shear.precision {sh['precision']} -> {2 * sh['precision']:g}",
            shear__precision=2 * sh["precision"])
    if len(target["seeds"]) > 2:
        variant(f"seeds {len(target['seeds'])} -> 2", seeds=target["seeds"][:2])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measured", default=str(REPO / "config" / "config.yaml"))
    parser.add_argument("--target", default=str(REPO / "config" / "paper.yaml"))
    parser.add_argument("--root", default=str(REPO),
                        help="folder holding results/, logs/ and benchmarks/")
    parser.add_argument("--goal", type=float, default=2000.0, help="core-hours")
    args = parser.parse_args()
    measured = yaml.safe_load(open(args.measured))
    target = yaml.safe_load(open(args.target))
    # a key the target leaves to the schema's default
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    target["nearfield"].setdefault(
        "lowest_rate", schema["properties"]["nearfield"]["properties"]["lowest_rate"]["default"])
    campaign = measured["campaign"]
    root = Path(args.root)
    results, logs, bench = (root / d / campaign for d in ("results", "logs", "benchmarks"))
    moduli = moduli_of(results)
    runs = measured_shear_runs(results, logs, measured["shear"]["strain_step_max"], moduli)
    qs_runs = measured_quasistatic_runs(results, logs, bench)
    if not runs or not qs_runs:
        raise run_campaign_first(f"no finished shear or quasi-static runs under {results}",
                                 args.measured, root)
    shear, qs = shear_table(runs), quasistatic_table(qs_runs)
    pd.set_option("display.width", 160)
    pd.set_option("display.max_rows", 500)

    n_m = measured["n_particles"]
    print(f"{machine_line()}; measured: campaign {campaign!r} (results/{campaign}), N = {n_m}, "
          f"{len(runs)} shear runs (LAMMPS loop times) and {len(qs_runs)} quasi-static runs "
          "(Snakemake benchmark wall seconds), one core per job")
    frame = pd.DataFrame(runs)
    mismatch = ~np.isclose(frame["dt"], frame["dt_h5"], rtol=1e-5)
    print(f"logs parsed: {len(runs)} shear logs, time step of the log = HDF5 attr dt in "
          f"{int((~mismatch).sum())}/{len(runs)}; stopped by precision "
          f"{int((frame['stop_reason'] == 'precision').sum())}, by strain_max "
          f"{int((frame['stop_reason'] == 'strain_max').sum())}")

    print("\nmeasured shear runs, per (law, phi): dt_stiff (median dt of the runs not capped by "
          "strain_step_max), dt of the plain runs at the two lowest rates (each set from its "
          "start, the end state of the next higher rate), core-s per particle-step (min, max "
          "over near-field models and rates)")
    per_lp = shear.groupby(["law", "phi"]).agg(
        dt_stiff=("dt_stiff", "first"), c_min=("core_s_per_particle_step", "min"),
        c_max=("core_s_per_particle_step", "max"))
    plain_dt = shear[shear["nearfield"] == "none"].pivot_table(
        index=["law", "phi"], columns="rate_G", values="dt")
    for rate in sorted(plain_dt.columns)[:2][::-1]:
        per_lp.insert(1, f"dt at {rate:g}", plain_dt[rate])
    print(per_lp.to_string(float_format=fmt))
    print("\nmeasured stop-rule statistics per rate (plain runs, mean over (law, phi)): "
          "transient, correlation strain tau, r = std/|mean|, strain reached, runs at "
          "strain_max")
    plain = shear[shear["nearfield"] == "none"]
    per_rate = plain.groupby("rate_G").agg(
        transient=("strain_transient", "mean"), tau=("correlation_strain", "mean"),
        r=("rel_std", "mean"), strain=("strain_total", "mean"),
        at_strain_max=("n_strain_max", "sum"), runs=("n_seeds", "sum"))
    print(per_rate.sort_index(ascending=False).to_string(float_format=fmt))

    # self-check: the stop-rule model applied to the measured config itself
    sh_m = measured["shear"]
    predicted = [
        stop_strain(r["strain_transient"], r["correlation_strain"], r["rel_std"], n_m, n_m,
                    StopRule.from_config(sh_m, "shear"), check=sh_m["strain_restart"],
                    spacing=sh_m["strain_sample"])
        for r in runs
    ]
    print(f"self-check (model at the measured N, precision and strain_max, per run): "
          f"{np.sum(predicted):.0f} strain units predicted against "
          f"{frame['strain_total'].sum():.0f} run")

    print("\nmeasured quasi-static runs per (law, phi): core-s per particle-iteration "
          "(benchmark s / (N iterations)), iterations per step, transient, tau, r, strain "
          "reached, runs at strain_max, benchmark s (sum over seeds)")
    cols = ["law", "phi", "core_s_per_particle_iteration", "iterations_per_step",
            "strain_transient", "correlation_strain", "rel_std", "strain_total",
            "n_strain_max", "seconds"]
    print(qs[cols].to_string(index=False, float_format=fmt))
    qf = pd.DataFrame(qs_runs)
    print(f"quasi-static: {qf['seconds'].sum():.0f} s of job wall time, "
          f"{qf['cpu_seconds'].sum():.0f} s CPU, {qf['loop_seconds'].sum():.0f} s inside "
          f"LAMMPS's minimiser loops ({qf['loop_seconds'].sum() / qf['seconds'].sum():.0%}: "
          "the rest is start-up and the per-step Python/LAMMPS commands)")

    sh, qt = target["shear"], target["quasistatic"]
    print(f"\ntarget: campaign {target['campaign']!r}, N = {target['n_particles']}, "
          f"{len(target['seeds'])} seeds; shear rates {sh['rates']} (units {sh['rate_units']}),"
          f" precision {sh['precision']}, strain_steady_min {sh['strain_steady_min']}, "
          f"strain_max {sh['strain_max']}, checks every {sh['strain_restart']}; quasi-static "
          f"dgamma {qt['dgamma']:g}, precision {qt['precision']}, strain_steady_min "
          f"{qt['strain_steady_min']}, strain_max {qt['strain_max']}; QS iterations per step "
          f"x (N/{n_m})^{QS_ITERATIONS_N_EXPONENT:.3g} = "
          f"{(target['n_particles'] / n_m) ** QS_ITERATIONS_N_EXPONENT:.2f}")
    est = estimate(shear, qs, target, moduli)
    up = estimate(shear, qs, target, moduli, upper=True)

    print("\nestimated strain per run (stop rule), mean over the curves, per rate:")
    print(est[0].groupby("rate_G")["strain"].agg(["mean", "min", "max"])
          .sort_index(ascending=False).to_string(float_format=fmt))
    print(f"quasi-static strain per run: mean {est[1]['strain'].mean():.3g}, "
          f"min {est[1]['strain'].min():.3g}, max {est[1]['strain'].max():.3g}")

    print("\ncore-hours per law and stage (stop-rule estimate):")
    table = per_law_and_stage(*est)
    table.loc["all"] = table.sum()
    print(table.to_string(float_format=lambda x: f"{x:.4g}"))
    print("\nupper bound (every run to strain_max):")
    table_up = per_law_and_stage(*up)
    table_up.loc["all"] = table_up.sum()
    print(table_up.to_string(float_format=lambda x: f"{x:.4g}"))

    print("\nwhere the hours go (stop-rule estimate; upper bound beside):")
    where = where_the_hours_go(*est)
    where["upper_core_hours"] = where_the_hours_go(*up)["core_hours"]
    print(where.to_string(index=False, float_format=lambda x: f"{x:.3g}"))

    print("\nmost expensive points (stop-rule estimate):")
    top = pd.concat([est[0].assign(stage="shear"),
                     est[1].assign(stage="quasi-static", nearfield="-")])
    print(top.nlargest(8, "core_hours")[["stage", "law", "nearfield", "phi", "rate_G",
                                         "strain", "steps", "core_hours"]]
          .to_string(index=False, float_format=fmt))

    n_runs = len(est[0]) * len(target["seeds"])
    n_qs = len(est[1]) * len(target["seeds"])
    tot, tot_up = total(est), total(up)
    print(f"\ntotal: {tot:.4g} core-hours (upper bound {tot_up:.4g}) in {n_runs} shear and "
          f"{n_qs} quasi-static runs")
    verdict = "under" if tot <= args.goal else "over"
    print(f"goal {args.goal:g} core-hours: estimate {verdict} by {abs(tot - args.goal):.4g} "
          f"({tot / args.goal:.2f}x the goal); upper bound {tot_up / args.goal:.2f}x")
    print("\nsensitivity of the quasi-static estimate (stop-rule strain):")
    qs_loop = quasistatic_table([r | {"seconds": r["loop_seconds"]} for r in qs_runs])
    print(f"  c_it from LAMMPS's minimiser loop time only (no start-up, no per-step commands):"
          f" {quasistatic_core_hours(qs_loop, target)['core_hours'].sum():.4g} core-hours "
          f"(as above: {est[1]['core_hours'].sum():.4g})")
    drops = qf.groupby(["law", "phi"])[["drop_fraction", "iterations_drop",
                                        "iterations_elastic"]].mean()
    print(f"  measured: {drops['drop_fraction'].mean():.1%} of the steps end in a stress drop "
          f"(range {drops['drop_fraction'].min():.1%} to {drops['drop_fraction'].max():.1%}), "
          f"those take {np.nanmedian(drops['iterations_drop'] / drops['iterations_elastic']):.2g}x "
          "the iterations of an elastic step (median over (law, phi))")
    qs_drop = qs.set_index(["law", "phi"])
    qs_drop["iterations_per_step"] = drops["iterations_drop"].fillna(
        qs_drop["iterations_per_step"])
    qs_drop = qs_drop.reset_index()
    print(f"  every step of the N = {target['n_particles']} runs a plastic one (the iterations "
          f"of a measured drop step, x N^{QS_ITERATIONS_N_EXPONENT:.3g}): "
          f"{quasistatic_core_hours(qs_drop, target)['core_hours'].sum():.4g} core-hours")
    worst = quasistatic_core_hours(qs_drop, target, upper=True)["core_hours"].sum()
    print(f"  worst corner, every step plastic and every quasi-static run to strain_max: "
          f"{worst:.4g} core-hours, total with the shear upper bound "
          f"{worst + up[0]['core_hours'].sum():.4g}")
    for label, cfg in knobs(target):
        if label.startswith("quasistatic.strain_max") or label.startswith("quasistatic.dgamma"):
            w = quasistatic_core_hours(qs_drop, cfg, upper=True)["core_hours"].sum()
            print(f"    with {label}: {w:.4g}, total {w + up[0]['core_hours'].sum():.4g}")

    print("\nknobs (each alone; configs not changed):")
    print(f"  {'as configured':<42} {tot:10.4g} {tot_up:10.4g}")
    for label, cfg in knobs(target):
        print(f"  {label:<42} {total(estimate(shear, qs, cfg, moduli)):10.4g} "
              f"{total(estimate(shear, qs, cfg, moduli, upper=True)):10.4g}")
    print("  (columns: stop-rule estimate, upper bound, core-hours)")


if __name__ == "__main__":
    main()
