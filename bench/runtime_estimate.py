"""Runtime estimates of a finished campaign's jobs against their measured wall times.

    python bench/runtime_estimate.py [config/config.yaml]

For every shear and quasi-static run of the campaign, the one-core estimate that set its time
limit and its checkpoint spacing (``analysis.runtime``, from the stiffness of its start
configuration, as the workflow computes it) against the wall time in its Snakemake benchmark
file, and the time step the estimate assumed against the one the run took. The estimate is
to strain_max; a run the stop rule ends earlier takes less. Prints, per stage and (law, phi),
the range of measured / estimated, and the worst factor between the two; the last line says
whether every (law, phi) is within 3x. Output committed as ``bench/runtime_estimate.out``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import pandas as pd
import yaml

from analysis import grid, runtime

LIMIT = 3.0


def wall_seconds(results: Path, run: Path) -> float:
    bench = Path(str(run).replace("results/", "benchmarks/", 1)) / "lammps.tsv"
    return float(pd.read_csv(bench, sep="\t")["s"].iloc[0])


def statics_file(results: Path, parts: dict[str, str]) -> Path:
    return results / grid.path(grid.MODULUS, law=parts["law"], phi=parts["phi"])


def shear_rows(config: dict, results: Path) -> list[dict]:
    rows = []
    units = config["shear"]["rate_units"]
    rates = [grid.path_number(r) for r in sorted(config["shear"]["rates"], reverse=True)]
    for h5 in sorted((results / "shear").rglob("stress.h5")):
        run = h5.parent
        parts = dict(p.split("~", 1) for p in run.relative_to(results / "shear").parts)
        with h5py.File(h5, "r") as handle:
            rate_estar = float(handle.attrs["rate_Estar"])
            dt = float(handle.attrs["dt"])
            integrator = str(handle.attrs.get("integrator", "euler"))
        rate = parts[f"rate_{units}"]
        i = rates.index(rate)
        previous = None
        if config["shear"]["chain_rates"] and i > 0:
            previous = run.parent.parent / f"rate_{units}~{rates[i - 1]}" / run.name / "stress.h5"
        modulus = statics_file(results, parts)
        seed = int(parts["seed"])
        estimate = runtime.shear_job_seconds(config, rate_estar, parts["nearfield"], seed,
                                             modulus, previous, integrator)
        dt_estimate = runtime.shear_job_time_step(config, rate_estar, seed, modulus, previous,
                                                  integrator)
        rows.append({"stage": "shear", "law": parts["law"], "phi": parts["phi"],
                     "estimate_s": estimate, "wall_s": wall_seconds(results, run),
                     "dt_ratio": dt / dt_estimate})
    return rows


def quasistatic_rows(config: dict, results: Path) -> list[dict]:
    rows = []
    for h5 in sorted((results / "quasistatic").rglob("stress.h5")):
        run = h5.parent
        parts = dict(p.split("~", 1) for p in run.relative_to(results / "quasistatic").parts)
        modulus = statics_file(results, parts)
        estimate = runtime.quasistatic_job_seconds(config, int(parts["seed"]), modulus)
        rows.append({"stage": "quasistatic", "law": parts["law"], "phi": parts["phi"],
                     "estimate_s": estimate, "wall_s": wall_seconds(results, run),
                     "dt_ratio": float("nan")})
    return rows


def main() -> None:
    config_file = Path(sys.argv[1] if len(sys.argv) > 1 else "config/config.yaml")
    config = yaml.safe_load(config_file.read_text())
    results = Path("results") / config["campaign"]
    if not any(results.glob("*/**/stress.h5")):
        sys.exit(f"no finished shear or quasi-static runs under {results}: run the campaign "
                 "first, from the repository (this script reads results/ and benchmarks/ "
                 f"there):\n  .venv/bin/snakemake --cores 2 --configfile {config_file}\n"
                 "(for the default campaign, config/config.yaml: `make run`)")
    frame = pd.DataFrame(shear_rows(config, results) + quasistatic_rows(config, results))
    frame["ratio"] = frame["wall_s"] / frame["estimate_s"]
    frame["factor"] = frame["ratio"].where(frame["ratio"] >= 1, 1 / frame["ratio"])
    print(f"campaign {config['campaign']}: {len(frame)} jobs, N = {config['n_particles']}")
    print("measured wall time / one-core estimate to strain_max, per stage and (law, phi):")
    table = frame.groupby(["stage", "law", "phi"]).agg(
        jobs=("ratio", "size"), ratio_min=("ratio", "min"), ratio_max=("ratio", "max"),
        worst_factor=("factor", "max"), wall_s_total=("wall_s", "sum"),
        estimate_s_total=("estimate_s", "sum"))
    with pd.option_context("display.width", 120, "display.precision", 3):
        print(table.to_string())
    dt = frame["dt_ratio"].dropna()
    print(f"time step taken / time step estimated (shear): {dt.min():.6f} to {dt.max():.6f}")
    worst = frame["factor"].max()
    verdict = "PASS" if worst <= LIMIT else "FAIL"
    print(f"every (law, phi) within {LIMIT:g}x of its measured wall time: worst factor "
          f"{worst:.2f}: {verdict}")


if __name__ == "__main__":
    main()
