"""The quasi-static stage of two campaigns on the same packings, run by run (issue 19).

    .venv/bin/python bench/quasistatic_stage.py BASELINE CANDIDATE [--campaign default]
        [--output FILE]

BASELINE and CANDIDATE are project folders that ran the same config's quasi-static stage
(``results/<campaign>/``, ``logs/<campaign>/`` and Snakemake's ``benchmarks/<campaign>/``) on
the same machine: for issue 19, a fresh clone of 7f876cb (FIRE with LAMMPS's tmax 10) and one
of today's main. Per (law, phi, seed): the relaxation and commit that made each run, the CPU
seconds of its LAMMPS loops (from its log: each "Loop time" times its "CPU use"; the loops
are over 90% of a quasi-static job, and Snakemake's benchmark ``cpu_time`` samples the job
and misses part of its time), its job's wall seconds (the benchmark's ``s``), its relaxation
iterations (the HDF5 ``iterations``), and z = (candidate - baseline) /
sqrt(err_b^2 + err_c^2) of sigma_y, N1_y and N2_y (``tables/quasistatic.csv``). Then the
totals: the ratio of core-seconds and of iterations; per quantity sum z^2 against chi^2
with one degree of freedom per run (p) and the largest |z|; the stress drops (count per
strain and mean size, from the tables); and the
acceptance of issue 19: at least 3x fewer core-seconds in all, p > 0.01
for sigma_y and no |z| above 3.5. The packings must be the same files (compared by hash).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis import grid, runtime  # noqa: E402
from analysis.io import read_timeseries  # noqa: E402
from analysis.provenance import cpu_model  # noqa: E402

KEYS = ["law", "phi", "seed"]
QUANTITIES = ["sigma_y", "N1_y", "N2_y"]
#: issue 19's acceptance: the speed-up in core-seconds, the p-value of sum z^2, the largest |z|
SPEEDUP_MIN, P_MIN, Z_MAX = 3.0, 0.01, 3.5


def run_folder(kind: str, law: str, phi: float, seed: int) -> Path:
    return Path(kind) / f"law~{law}" / f"phi~{grid.path_number(phi)}" / f"seed~{seed}"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def loop_cpu_seconds(log: Path) -> float:
    """CPU seconds of a run's LAMMPS loops: every "Loop time of T" times the "P% CPU use"
    that follows it (100% where none does: the runs of no step)."""
    lines = log.read_text().splitlines()
    total = 0.0
    for i, line in enumerate(lines):
        if line.startswith("Loop time of "):
            seconds = float(line.split()[3])
            following = next((x for x in lines[i + 1:i + 3] if x.strip()), "")
            share = float(following.split("%")[0]) / 100 if "% CPU use" in following else 1.0
            total += seconds * share
    return total


def campaign_runs(project: Path, campaign: str) -> pd.DataFrame:
    """One row per quasi-static run: the table's yields and errors, core-seconds, wall
    seconds, iterations, relaxation, commit and the packing's hash."""
    table = pd.read_csv(project / "results" / campaign / "tables" / "quasistatic.csv")
    rows = []
    for record in table.to_dict("records"):
        where = run_folder("quasistatic", record["law"], record["phi"], record["seed"])
        bench = pd.read_csv(project / "benchmarks" / campaign / where / "lammps.tsv", sep="\t")
        frame, attrs = read_timeseries(project / "results" / campaign / where / "stress.h5")
        versions = attrs["versions"]
        at = {"law": record["law"], "seed": record["seed"], "phi": float(record["phi"])}
        packing = project / "results" / campaign / grid.path(grid.PACKING, **at)
        statics = project / "results" / campaign / grid.path(grid.MODULUS, **at)
        contrast = (json.loads(statics.read_text())["G"]
                    * runtime.packing_stability(statics, int(record["seed"])))
        rows.append({**{k: record[k] for k in KEYS},
                     **{q: record[q] for q in QUANTITIES},
                     **{f"{q}_err": record[f"{q}_err"] for q in QUANTITIES},
                     **{k: record[k] for k in ("n_events", "mean_drop", "strain_steady")},
                     "core_s": loop_cpu_seconds(project / "logs" / campaign / where
                                                / "lammps.log"),
                     "bench_cpu_s": float(bench["cpu_time"].iloc[-1]),
                     "wall_s": float(bench["s"].iloc[-1]),
                     "iterations": int(frame["iterations"].sum()),
                     "per_step": float(frame["iterations"].iloc[1:].mean()),
                     "contrast": contrast, "n_particles": int(attrs["n_particles"]),
                     "relax": attrs["relax"], "commit": versions.get("git_commit", "?"),
                     "packing": digest(packing)})
    return pd.DataFrame(rows).set_index(KEYS).sort_index()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline", type=Path)
    parser.add_argument("candidate", type=Path)
    parser.add_argument("--campaign", default="default")
    parser.add_argument("--output", type=Path, default=None)
    args = parser.parse_args(argv)
    out = open(args.output, "w") if args.output else sys.stdout

    def say(line: str = "") -> None:
        print(line, file=out, flush=True)

    base = campaign_runs(args.baseline, args.campaign)
    cand = campaign_runs(args.candidate, args.campaign)
    if not base.index.equals(cand.index):
        raise SystemExit("the two campaigns ran different (law, phi, seed) sets")
    same_packings = bool((base["packing"] == cand["packing"]).all())

    cpu = cpu_model()
    say("# the quasi-static stage, baseline against candidate (bench/quasistatic_stage.py)")
    say(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {cpu}, {os.cpu_count()} "
        f"cores; both campaigns run by Snakemake on this machine, --cores {os.cpu_count()}")
    for name, frame in (("baseline", base), ("candidate", cand)):
        say(f"# {name}: relax {', '.join(sorted(set(frame['relax'])))}; commit "
            f"{', '.join(sorted(set(frame['commit'])))}")
    say(f"# the same packings (sha256 of every packing.data): {'yes' if same_packings else 'NO'}")
    say("# core_s: CPU seconds of the run's LAMMPS loops (each Loop time x its CPU use, from "
        "its log: Snakemake's benchmark cpu_time samples the job and misses part of it); it: "
        "relaxation iterations; z = (candidate - baseline) / combined error")
    say(f"{'law':>9} {'phi':>5} {'seed':>4} {'core_s b':>9} {'core_s c':>9} {'x':>5} "
        f"{'it b':>9} {'it c':>9} {'x':>5} {'sigma_y b':>10} {'sigma_y c':>10} "
        f"{'z sig':>6} {'z N1':>6} {'z N2':>6}")
    z = {}
    for q in QUANTITIES:
        z[q] = (cand[q] - base[q]) / np.sqrt(base[f"{q}_err"] ** 2 + cand[f"{q}_err"] ** 2)
    for key in base.index:
        b, c = base.loc[key], cand.loc[key]
        law, phi, seed = key
        say(f"{law:>9} {phi:5.2f} {seed:4d} {b['core_s']:9.1f} {c['core_s']:9.1f} "
            f"{b['core_s'] / c['core_s']:5.2f} {b['iterations']:9d} {c['iterations']:9d} "
            f"{b['iterations'] / c['iterations']:5.2f} {b['sigma_y']:10.3e} "
            f"{c['sigma_y']:10.3e} {z['sigma_y'][key]:6.2f} {z['N1_y'][key]:6.2f} "
            f"{z['N2_y'][key]:6.2f}")
    say()
    speedup = base["core_s"].sum() / cand["core_s"].sum()
    say(f"## totals over {len(base)} runs")
    say(f"core-seconds in the loops: baseline {base['core_s'].sum():.0f}, candidate "
        f"{cand['core_s'].sum():.0f}: {speedup:.2f}x")
    say(f"the jobs (Snakemake's benchmarks): wall seconds {base['wall_s'].sum():.0f} and "
        f"{cand['wall_s'].sum():.0f} ({base['wall_s'].sum() / cand['wall_s'].sum():.2f}x), "
        f"sampled cpu_time {base['bench_cpu_s'].sum():.0f} and "
        f"{cand['bench_cpu_s'].sum():.0f}")
    say(f"iterations: baseline {base['iterations'].sum()}, candidate "
        f"{cand['iterations'].sum()}: {base['iterations'].sum() / cand['iterations'].sum():.2f}x")
    rate_ratio = ((cand["n_events"] / cand["strain_steady"])
                  / (base["n_events"] / base["strain_steady"]))
    say(f"stress drops in the steady windows: baseline {base['n_events'].sum()} over "
        f"{base['strain_steady'].sum():.2f} strain units, candidate {cand['n_events'].sum()} "
        f"over {cand['strain_steady'].sum():.2f}; per run, candidate / baseline: drops per "
        f"strain median {rate_ratio.median():.3f} (quartiles {rate_ratio.quantile(0.25):.3f}, "
        f"{rate_ratio.quantile(0.75):.3f}), mean drop size median "
        f"{(cand['mean_drop'] / base['mean_drop']).median():.3f}")
    for q in QUANTITIES:
        chi2 = float((z[q] ** 2).sum())
        say(f"{q}: sum z^2 = {chi2:.1f} over {len(base)} runs, p = "
            f"{stats.chi2.sf(chi2, len(base)):.3f}; largest |z| = {np.abs(z[q]).max():.2f}")
    say()
    say("## the runtime model (analysis/runtime.py) against the candidate's runs: iterations "
        "per step A (G dt_stable)^-B")
    model = np.array([runtime.quasistatic_iterations(n, 1.0, c) for n, c in
                      zip(cand["n_particles"], cand["contrast"], strict=True)])
    ratio = cand["per_step"].to_numpy() / model
    say(f"A = {runtime.QS_ITERATIONS_A:g}, B = {runtime.QS_ITERATIONS_B:g}: measured / "
        f"estimated {ratio.min():.2f} to {ratio.max():.2f}, median {np.median(ratio):.2f}")
    slope, intercept = np.polyfit(np.log(cand["contrast"]), np.log(cand["per_step"]), 1)
    say(f"least squares on the logarithms: A = {np.exp(intercept):.3g}, B = {-slope:.3g}")
    p_sigma = stats.chi2.sf(float((z["sigma_y"] ** 2).sum()), len(base))
    checks = {
        f"at least {SPEEDUP_MIN:g}x fewer core-seconds": speedup >= SPEEDUP_MIN,
        f"sigma_y agrees as a whole (p > {P_MIN:g})": p_sigma > P_MIN,
        f"no |z| above {Z_MAX:g}": all(np.abs(z[q]).max() <= Z_MAX for q in QUANTITIES),
        "the same packings": same_packings,
    }
    say()
    for what, ok in checks.items():
        say(f"{'PASS' if ok else 'FAIL'}: {what}")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
