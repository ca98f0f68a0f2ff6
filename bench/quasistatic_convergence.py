"""Convergence of the zero-rate limit: the quasi-static yield stress sigma_y at small N.

Shows, at one state point (default: Hertz, power1.5, phi = 0.85, seeds 1 and 2, N = 200, the
default campaign's packings), that the campaign's quasi-static protocol (FIRE, strain step
dgamma = 1e-3, net-force tolerance ftol_rel = 1e-4) is converged:

1. halving the strain step (dgamma 1e-3 -> 5e-4) changes sigma_y by less than its error;
2. tightening the force tolerance ten times (ftol_rel 1e-4 -> 1e-5) likewise;
3. the relaxation: FIRE agrees with steepest descent (``overdamped``: the equation of motion
   without flow, the faithful zero-rate dynamics), with CG, and with FIRE at LAMMPS's largest
   step (``fire-t10``: tmax 10, the default to 7f876cb; today's is 5, relax_setup.lmp);

every variant a real ``python -m analysis.launcher quasistatic`` job with the same stop rule
(by default the campaign's, config/config.yaml ``quasistatic``), so that the errors are
comparable. The
seeds are combined: sigma_y = (s_1 + s_2) / 2 with the error sqrt(e_1^2 + e_2^2) / 2 (e_i the
standard error of each run's steady mean). Each comparison prints diff = variant - campaign
setting, |diff| / err_campaign and |diff| / sqrt(err_campaign^2 + err_variant^2) (the
combined error), and PASS when |diff| <= 2 combined errors; also the strain up to which a
variant follows the campaign setting's stress-strain path (the same minima, step by step), and
the core-seconds (user + system CPU time of the job and its children) of every run.
``--soft-law power5`` (or piecewise) repeats item 3 at a soft law. After the comparisons: the
mean sigma_xy per strain bin over every run of the state point (a start-up transient that the
stop rule's window still holds shows as low early bins), and the campaign's own sigma_y (its
quasistatic_mean.csv, its shorter stop rule) against the campaign setting's here, with a check
that the campaign's runs repeat the campaign setting's here step by step.

4. The dynamic route, from a finished campaign's tables (``--tables``, default
   results/default/tables): for every (law, phi), the flow curve without near-field drag as
   sigma(rate) / sigma_y at each rate (it should fall toward 1 as the rate drops), and whether
   the 95% interval [yield_lo, yield_hi] of the Herschel-Bulkley fit with a free yield contains
   the quasi-static sigma_y (if not: the bias free - sigma_y in units of
   sqrt(stderr_free^2 + err_qs^2)).

Run from the repository root, on an otherwise idle machine (the costs are CPU times, but two
jobs run at once by default: ``--jobs 1`` for one)::

    .venv/bin/python bench/quasistatic_convergence.py > bench/quasistatic_convergence.out 2>&1

(a few minutes on 2 cores). The same comparisons with longer runs and smaller errors (about
700 core-s)::

    .venv/bin/python bench/quasistatic_convergence.py --precision 0.025 \
        --strain-steady-min 3 --strain-max 10 --workdir /tmp/qs_conv_long --skip-tables

The second state point, the costliest of the default (n = 5 at phi = 0.70), over the first 0.3
strain units only (steepest descent took more than 11 minutes to relax a single stress drop
there, so a run to the campaign's strain_max takes hours), in about 3 minutes::

    .venv/bin/python bench/quasistatic_convergence.py --law power5 --phi 0.7 \
        --variants fire-t10 overdamped --skip-tables --strain-max 0.3 \
        --strain-transient-min 0.1 --strain-steady-min 0.1 --precision 1e-9 \
        > bench/quasistatic_convergence_n5.out

Run folders go to ``--workdir`` (default /tmp/quasistatic_convergence; ``--reuse`` keeps the
finished runs there instead of running them again). ``--smoke`` runs every job to strain 0.005
only (seconds), to check the script. A missing campaign packing is an error unless
``--make-packings``, which builds it under the workdir with the campaign's recipe
(config/config.yaml: Lubachevsky-Stillinger growth, then the compression through every phi
of the campaign up to the target).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.grid import path_number  # noqa: E402
from analysis.io import read_table, read_timeseries  # noqa: E402

INPUTS = ROOT / "lammps_inputs"

#: The campaign's quasi-static setting and the variants, as (relax, dgamma, ftol_rel).
VARIANTS: dict[str, tuple[str, float, float]] = {
    "campaign": ("fire", 1e-3, 1e-4),
    "dgamma/2": ("fire", 5e-4, 1e-4),
    "ftol/10": ("fire", 1e-3, 1e-5),
    "cg": ("cg", 1e-3, 1e-4),
    "overdamped": ("overdamped", 1e-3, 1e-4),
    "fire-t10": ("fire", 1e-3, 1e-4),
}
#: LAMMPS variables of a variant beyond its setting: FIRE's largest step at LAMMPS's default,
#: 10x its first (the default to 7f876cb; relax_setup.lmp)
EXTRA_VARS: dict[str, list[str]] = {"fire-t10": ["--var", "fire_tmax", "10"]}
#: (item, what, variant compared with the campaign setting)
COMPARISONS = (
    ("1", "strain step halved, dgamma 1e-3 -> 5e-4", "dgamma/2"),
    ("2", "force tolerance 10x tighter, ftol_rel 1e-4 -> 1e-5", "ftol/10"),
    ("3a", "FIRE vs steepest descent (overdamped)", "overdamped"),
    ("3b", "FIRE vs CG", "cg"),
    ("3c", "FIRE vs FIRE with LAMMPS's tmax 10", "fire-t10"),
)
SOFT_VARIANTS = ("campaign", "cg", "overdamped", "fire-t10")
PASS_FACTOR = 2.0  # PASS when |diff| <= PASS_FACTOR x combined error
PATH_TOL = 0.01  # same path while |sigma_xy - sigma_xy(campaign)| <= PATH_TOL |sigma_y|


@dataclass
class Run:
    """One quasi-static job."""

    law: str
    phi: float
    seed: int
    variant: str
    outdir: Path
    packing: Path
    result: dict = field(default_factory=dict)

    @property
    def setting(self) -> tuple[str, float, float]:
        return VARIANTS[self.variant]


def law_args(law: str) -> str:
    """pair_style spg arguments of a law name: 'power1.5' -> 'power 1.5'."""
    return "piecewise" if law == "piecewise" else f"power {law.removeprefix('power')}"


def atom_count(data: Path) -> int | None:
    """The atom count of a LAMMPS data file (its header's "N atoms" line)."""
    with data.open() as handle:
        for line in handle:
            words = line.split()
            if len(words) == 2 and words[1] == "atoms":
                return int(words[0])
    return None


def header() -> str:
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain",
                            "--untracked-files=no"], capture_output=True, text=True).stdout
    changed = ", ".join(line[3:] for line in dirty.splitlines() if line.strip())
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f"# quasi-static convergence; date {now}; nproc {os.cpu_count()};"
            f" load average (1, 5, 15 min) {load}; commit {commit}"
            f"{' + uncommitted changes to ' + changed if changed else ''}")


# --------------------------------------------------------------------------------------------
# Running the jobs
# --------------------------------------------------------------------------------------------


def launch_command(run: Run, stop: dict) -> list[str]:
    relax, dgamma, ftol_rel = run.setting
    attrs = {"law": run.law, "phi": run.phi, "seed": run.seed,
             "n_particles": atom_count(run.packing),
             "relax": relax, "variant": run.variant}
    return [
        sys.executable, "-m", "analysis.launcher", "--log", str(run.outdir / "lammps.log"),
        "--describe", f"quasi-static {run.law} phi={path_number(run.phi)} seed={run.seed}"
        f" {run.variant}", "quasistatic",
        "--input", str(INPUTS / "in.quasistatic"), "--outdir", str(run.outdir),
        "--start", str(run.packing), "--h5", str(run.outdir / "stress.h5"),
        "--attrs", json.dumps(attrs),
        "--chunk-strain", str(stop["chunk"]), "--precision", str(stop["precision"]),
        "--strain-steady-min", str(stop["strain_steady_min"]),
        "--strain-max", str(stop["strain_max"]),
        "--strain-transient-min", str(stop["strain_transient_min"]),
        "--var", "data_in", str(run.packing), "--var", "law", law_args(run.law),
        "--var", "inputs", str(INPUTS), "--var", "dgamma", f"{dgamma:g}",
        "--var", "relax", relax, "--var", "ftol_rel", f"{ftol_rel:g}",
        "--var", "outdir", str(run.outdir), *EXTRA_VARS.get(run.variant, []),
    ]


def run_jobs(runs: list[Run], stop: dict, parallel: int, reuse: bool) -> None:
    """Run the jobs, ``parallel`` at a time, recording the core-seconds of each
    (os.wait4: user + system time of the launcher and of the job it waited for)."""
    todo = []
    for run in runs:
        cost = run.outdir / "cost.json"
        if reuse and cost.exists() and (run.outdir / "stress.h5").exists():
            run.result = json.loads(cost.read_text()) | {"reused": True}
        else:
            shutil.rmtree(run.outdir, ignore_errors=True)
            run.outdir.mkdir(parents=True)
            todo.append(run)
    # the slowest first, so that the two cores stay busy to the end
    order = {"overdamped": 0, "fire-t10": 1, "dgamma/2": 2, "ftol/10": 3, "cg": 4,
             "campaign": 5}
    todo.sort(key=lambda r: order[r.variant])
    running: dict[int, tuple[Run, subprocess.Popen, float]] = {}
    while todo or running:
        while todo and len(running) < parallel:
            run = todo.pop(0)
            with (run.outdir / "launcher.err").open("w") as err:
                proc = subprocess.Popen(launch_command(run, stop), cwd=ROOT,
                                        stdout=subprocess.DEVNULL, stderr=err)
            running[proc.pid] = (run, proc, time.monotonic())
        pid, status, usage = os.wait4(-1, 0)
        if pid not in running:
            continue
        run, proc, start = running.pop(pid)
        proc.returncode = os.waitstatus_to_exitcode(status)
        run.result = {"core_s": usage.ru_utime + usage.ru_stime,
                      "wall_s": time.monotonic() - start, "returncode": proc.returncode}
        if proc.returncode != 0:
            message = (run.outdir / "launcher.err").read_text().strip()
            print(f"# FAILED: {run.law} phi={path_number(run.phi)} seed={run.seed} {run.variant}:"
                  f" {message}", flush=True)
        (run.outdir / "cost.json").write_text(json.dumps(run.result))


def read_run(run: Run) -> None:
    """Add the stop rule's verdict and the run's statistics to ``run.result``."""
    path = run.outdir / "stress.h5"
    if run.result.get("returncode", 0) != 0 or not path.exists():
        run.result |= {"sigma_y": math.nan, "err": math.nan}
        return
    frame, attrs = read_timeseries(path)
    window = frame["strain"] >= attrs["strain_transient"]
    run.result |= {
        "sigma_y": float(attrs["steady_mean"]),
        "err": float(attrs["steady_sem"]),
        "strain_transient": float(attrs["strain_transient"]),
        "strain_steady": float(attrs["strain_steady"]),
        "strain_end": float(frame["strain"].iloc[-1]),
        "stop_reason": str(attrs["stop_reason"]),
        "n_events": int(attrs["n_events"]),
        "iterations": float(frame["iterations"].iloc[1:].mean()),
        "iterations_steady": float(frame.loc[window, "iterations"].mean()),
        "fnorm_over_ftol": float(attrs["fnorm_max"]) / float(attrs["ftol"]),
    }
    run.result["series"] = (frame["strain"].to_numpy(), frame["sigma_xy"].to_numpy())


def same_path_strain(run: Run, reference: Run) -> float:
    """Strain up to which ``run`` follows the reference's sigma_xy(strain) within PATH_TOL x
    |sigma_y| (at the reference's strains; the end of the shorter run if it never leaves)."""
    if "series" not in run.result or "series" not in reference.result:
        return math.nan
    s_ref, y_ref = reference.result["series"]
    s, y = run.result["series"]
    end = min(s_ref[-1], s[-1])
    keep = s_ref <= end + 1e-12
    s_ref, y_ref = s_ref[keep], y_ref[keep]
    y_at = np.interp(s_ref, s, y)
    scale = abs(reference.result["sigma_y"]) if math.isfinite(reference.result["sigma_y"]) \
        else np.abs(y_ref).max()
    off = np.nonzero(np.abs(y_at - y_ref) > PATH_TOL * scale)[0]
    return float(s_ref[off[0]]) if off.size else float(end)


# --------------------------------------------------------------------------------------------
# Packings
# --------------------------------------------------------------------------------------------


def make_packing(law: str, seed: int, phi: float, workdir: Path, notes: list) -> Path:
    """The campaign's packing recipe (config/config.yaml) under ``workdir``."""

    from analysis.io import write_lammps_data
    from analysis.packing import jammed_packing

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    base = workdir / "packings"
    target = base / f"law~{law}" / f"seed~{seed}" / f"phi~{path_number(phi)}" / "packing.data"
    if target.exists():
        return target
    start = time.monotonic()
    ls = base / f"seed~{seed}" / "ls.data"
    if not ls.exists():
        packing = jammed_packing(n=config["n_particles"], polydispersity=config["polydispersity"],
                                 distribution=config["radius_distribution"], seed=seed,
                                 growth_rate=config["packing"]["growth_rate"])
        ls.parent.mkdir(parents=True, exist_ok=True)
        write_lammps_data(ls, packing.positions, packing.radii, packing.box_length,
                          comment=f"Lubachevsky-Stillinger packing, seed {seed},"
                          f" phi {packing.phi:.6f}")
    phis = sorted(float(p) for p in config["phi"] if float(p) <= phi + 1e-12)
    start_file = ls
    for p in phis:  # each phi from the one below it, as rule compress does
        out = base / f"law~{law}" / f"seed~{seed}" / f"phi~{path_number(p)}" / "packing.data"
        if not out.exists():
            out.parent.mkdir(parents=True, exist_ok=True)
            command = [sys.executable, "-m", "analysis.launcher",
                       "--log", str(out.parent / "compress.log"),
                       "--describe", f"compression {law} seed {seed} phi {path_number(p)}",
                       "compress",
                       "--input", str(INPUTS / "in.compress"), "--var", "inputs", str(INPUTS),
                       "--var", "data_in", str(start_file), "--var", "law", law_args(law),
                       "--var", "target", path_number(p), "--var", "data_out", str(out),
                       "--var", "dphi", str(config["packing"]["dphi"]),
                       "--var", "ftol_rel", str(config["packing"]["ftol_rel"])]
            subprocess.run(command, cwd=ROOT, check=True)
        start_file = out
    notes.append(f"{target} built here ({time.monotonic() - start:.0f} s wall)")
    return target


def packing_for(args: argparse.Namespace, law: str, seed: int, notes: list) -> Path:
    path = (args.packings / f"law~{law}" / f"seed~{seed}" / f"phi~{path_number(args.phi)}"
            / "packing.data")
    if path.exists():
        return path
    if not args.make_packings:
        sys.exit(f"no packing {path}: run the campaign first, or pass --make-packings")
    notes.append(f"{path} missing")
    return make_packing(law, seed, args.phi, args.workdir, notes)


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def combined(runs: list[Run]) -> tuple[float, float]:
    """Seed mean of sigma_y and its error sqrt(sum e_i^2) / n."""
    values = np.array([r.result["sigma_y"] for r in runs])
    errors = np.array([r.result["err"] for r in runs])
    return float(values.mean()), float(np.sqrt(np.sum(errors**2)) / len(runs))


def print_runs(runs: list[Run]) -> None:
    print(f"{'variant':>10} {'seed':>4} {'sigma_y':>11} {'err':>9} {'err%':>5}"
          f" {'transient':>9} {'window':>6} {'end':>5} {'stop':>10} {'events':>6}"
          f" {'iter/step':>9} {'fmax/ftol':>9} {'core_s':>7} {'wall_s':>7} {'core_s/strain':>13}")
    for r in runs:
        x = r.result
        if not math.isfinite(x["sigma_y"]):
            print(f"{r.variant:>10} {r.seed:>4}  (no result)")
            continue
        print(f"{r.variant:>10} {r.seed:>4} {x['sigma_y']:11.4e} {x['err']:9.2e}"
              f" {100 * x['err'] / abs(x['sigma_y']):5.1f} {x['strain_transient']:9.3f}"
              f" {x['strain_steady']:6.3f} {x['strain_end']:5.3f} {x['stop_reason']:>10}"
              f" {x['n_events']:6d} {x['iterations']:9.1f} {x['fnorm_over_ftol']:9.2f}"
              f" {x['core_s']:7.1f} {x['wall_s']:7.1f} {x['core_s'] / x['strain_end']:13.2f}"
              f"{'  (reused)' if x.get('reused') else ''}")


def seed_z(run: Run, reference: Run) -> float:
    """|sigma_y difference| / combined error of one seed."""
    a, b = run.result, reference.result
    return abs(a["sigma_y"] - b["sigma_y"]) / math.hypot(a["err"], b["err"])


def print_comparisons(by_variant: dict[str, list[Run]], comparisons: tuple) -> list[str]:
    base_value, base_err = combined(by_variant["campaign"])
    base_cost = sum(r.result["core_s"] for r in by_variant["campaign"])
    print(f"campaign setting (fire, dgamma 1e-3, ftol_rel 1e-4), seeds combined:"
          f" sigma_y = {base_value:.4e} +- {base_err:.2e} ({100 * base_err / base_value:.1f}%),"
          f" {base_cost:.0f} core-s")
    print(f"criterion: PASS if |diff| <= {PASS_FACTOR:g} x combined error,"
          " combined = sqrt(err_campaign^2 + err_variant^2) (the variants treated as"
          " independent runs: conservative where they share part of their path);"
          " 'per seed': |diff| / combined error of each seed alone;"
          f" 'same path to' = the strain up to which each seed's sigma_xy stays within"
          f" {PATH_TOL:.0%} of sigma_y of the campaign setting's")
    print(f"{'item':>4} {'comparison':<52} {'sigma_y':>11} {'err':>9} {'diff':>10}"
          f" {'diff%':>6} {'|d|/err_c':>9} {'|d|/comb':>8} {'verdict':>7}"
          f" {'per seed':>10} {'same path to':>14} {'core_s':>7} {'cost x':>6}")
    verdicts = []
    for item, what, variant in comparisons:
        if variant not in by_variant:
            continue
        value, err = combined(by_variant[variant])
        diff = value - base_value
        comb = math.hypot(base_err, err)
        ok = abs(diff) <= PASS_FACTOR * comb
        verdict = "n/a" if not math.isfinite(diff / comb) else ("PASS" if ok else "FAIL")
        per_seed = " ".join(
            f"{seed_z(r, b):.2f}"
            for r, b in zip(by_variant[variant], by_variant["campaign"], strict=True))
        paths = " ".join(f"{same_path_strain(r, b):.3f}" for r, b in
                         zip(by_variant[variant], by_variant["campaign"], strict=True))
        cost = sum(r.result["core_s"] for r in by_variant[variant])
        print(f"{item:>4} {what:<52} {value:11.4e} {err:9.2e} {diff:+10.2e}"
              f" {100 * diff / base_value:+6.1f} {abs(diff) / base_err:9.2f}"
              f" {abs(diff) / comb:8.2f} {verdict:>7} {per_seed:>10} {paths:>14} {cost:7.0f}"
              f" {cost / base_cost:6.2f}")
        verdicts.append(f"{item} {verdict}")
    print(f"resolution: with these errors a systematic shift is detectable only above about"
          f" {PASS_FACTOR * math.sqrt(2) * base_err / base_value:.0%} of sigma_y"
          f" ({PASS_FACTOR:g} x sqrt(2) x the relative error)")
    return verdicts


STRAIN_BINS = (0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0)


def print_transient(runs: list[Run], campaign: list[Run], tables: Path, law: str,
                    phi: float) -> None:
    """Start-up transient check: mean sigma_xy per strain bin over every run here, and the
    campaign's own quasi-static sigma_y (its tables) against the campaign setting's here."""
    series = [r.result["series"] for r in runs if "series" in r.result]
    if not series:
        return
    end = max(s[-1] for s, _ in series)
    bins = [(lo, hi) for lo, hi in zip(STRAIN_BINS, STRAIN_BINS[1:], strict=False)
            if hi <= end + 1e-9]
    if len(bins) > 1:
        cells = []
        for lo, hi in bins:
            means = np.array([y[(s > lo) & (s <= hi)].mean() for s, y in series
                              if s[-1] >= hi - 1e-9])
            sem = means.std(ddof=1) / np.sqrt(means.size) if means.size > 1 else math.nan
            cells.append(f"{f'{means.mean():.4e}+-{sem:.1e}({means.size})':>24}")
        print("start-up transient: sigma_xy per strain bin, mean over the runs here that reach"
              " the bin's end (+- their scatter / sqrt(runs), the number of runs in brackets;"
              " runs of one packing share their first steps, so the early bins are less"
              " independent than that):")
        print("  " + "  ".join(f"{f'{lo:g}-{hi:g}':>24}" for lo, hi in bins))
        print("  " + "  ".join(cells))
    path = tables / "quasistatic_mean.csv"
    if not path.exists():
        return
    qs = read_table(path)
    row = qs[(qs["law"] == law) & np.isclose(qs["phi"], phi)]
    if row.empty:
        return
    same = []
    for r in campaign:
        theirs = (tables.parent / "quasistatic" / f"law~{law}" / f"phi~{path_number(phi)}"
                  / f"seed~{r.seed}" / "stress.h5")
        if theirs.exists() and "series" in r.result:
            frame, attrs = read_timeseries(theirs)
            y = frame["sigma_xy"].to_numpy()
            n = min(len(y), len(r.result["series"][1]))
            diff = np.abs(y[:n] - r.result["series"][1][:n]).max() / np.abs(y).max()
            same.append(f"seed {r.seed}: {n} steps to strain {frame['strain'].iloc[-1]:g},"
                        f" window from {attrs['strain_transient']:g}, max |diff| / max |sigma|"
                        f" = {diff:.1e}")
    if same:
        print("the campaign's own runs against the campaign setting here: " + "; ".join(same))
    value, err = float(row["sigma_y"].iloc[0]), float(row["sigma_y_err"].iloc[0])
    here, here_err = combined(campaign)
    ends = ", ".join(f"{r.result['strain_end']:g}" for r in campaign)
    print(f"the campaign's own sigma_y ({shown(path)}, its stop rule): {value:.4e} +- {err:.2e};"
          f" the campaign setting here (runs to strain {ends}): {here:.4e} +- {here_err:.2e};"
          f" campaign / here = {value / here:.3f}, (campaign - here) / combined error ="
          f" {(value - here) / math.hypot(err, here_err):+.1f}")


def state_point(args: argparse.Namespace, law: str, variants: tuple, comparisons: tuple,
                stop: dict, notes: list) -> list[str]:
    runs = []
    for seed in args.seeds:
        packing = packing_for(args, law, seed, notes)
        for variant in variants:
            outdir = (args.workdir / f"law~{law}" / f"phi~{path_number(args.phi)}" / f"seed~{seed}"
                      / variant.replace("/", "_"))
            runs.append(Run(law, args.phi, seed, variant, outdir, packing))
    run_jobs(runs, stop, args.jobs, args.reuse)
    for run in runs:
        read_run(run)
    by_variant = {v: [r for r in runs if r.variant == v] for v in variants}
    print(f"\n## {law}, phi = {path_number(args.phi)}, seeds {', '.join(map(str, args.seeds))}"
          f" (packings: {shown(runs[0].packing.parent.parent.parent)})")
    print("per run (transient, window, end: strain; iter/step: relaxation iterations per"
          " strain step; fmax/ftol: largest net force after a step / tolerance):")
    print_runs([r for v in variants for r in by_variant[v]])
    print()
    verdicts = print_comparisons(by_variant, comparisons)
    print_transient(runs, by_variant["campaign"], args.tables, law, args.phi)
    total = sum(r.result["core_s"] for r in runs)
    print(f"total {total:.0f} core-s for {len(runs)} runs")
    return [f"{law} {v}" for v in verdicts]


# --------------------------------------------------------------------------------------------
# Item 4: the dynamic route, from the campaign's tables
# --------------------------------------------------------------------------------------------


def shown(path: Path) -> str:
    """A path as the output shows it: relative to the repository where it lies inside."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return path.name


def dynamic_route(tables: Path) -> None:
    print(f"\n## 4. dynamic route, from {shown(tables)}")
    names = ("flow_mean.csv", "fits_hb.csv", "quasistatic_mean.csv")
    missing = [n for n in names if not (tables / n).exists()]
    if missing:
        print(f"tables missing: {', '.join(missing)} (the campaign has not finished there)")
        return
    flow = read_table(tables / "flow_mean.csv")
    fits = read_table(tables / "fits_hb.csv")
    qs = read_table(tables / "quasistatic_mean.csv")
    flow = flow[(flow["nearfield"] == "none") & (flow["mu"] == 0)]
    sigma_fits = fits[(fits["nearfield"] == "none") & (fits["mu"] == 0)
                      & (fits["quantity"] == "sigma")]
    rates = sorted({float(f"{r:.1g}") for r in flow["rate_G"]}, reverse=True)
    print("sigma(rate) / sigma_y, nearfield none, at eta_s gdot / G = "
          + ", ".join(f"{r:g}" for r in rates)
          + " (error of the ratio from both errors; * a seed ordered, left out of the fits);"
          " mono: the ratio falls at every lower rate;"
          " free HB fit: yield [95% interval] and whether it contains the quasi-static"
          " sigma_y (Student's t with n - 3 degrees of freedom, n the fitted rates: t = 12.7"
          " for n = 4, so a wide interval); z = (yield_free - sigma_y) /"
          " sqrt(stderr_free^2 + err_qs^2), normal errors, |z| > 2 a bias the interval hides;"
          " chi2: reduced chi^2 of the free / held (yield = sigma_y) fits")
    cols = " ".join(f"{'r=' + format(r, 'g'):>13}" for r in rates)
    print(f"{'law':>9} {'phi':>4} {'sigma_y':>10} {'err%':>5} {cols} {'mono':>4}"
          f" {'free yield [95%]':>34} {'n':>2} {'in':>3} {'z':>6} {'chi2 free/held':>15}  notes")
    n_in = n_rows = n_mono = n_bias = 0
    for _, q in qs.sort_values(["law", "phi"]).iterrows():
        law, phi, sy, ey = q["law"], float(q["phi"]), float(q["sigma_y"]), float(q["sigma_y_err"])
        curve = flow[(flow["law"] == law) & np.isclose(flow["phi"], phi)]
        cells, ratios = [], []
        for rate in rates:
            row = curve[np.isclose(curve["rate_G"], rate, rtol=0.3)]
            if row.empty:
                cells.append(f"{'-':>13}")
                continue
            s, es = float(row["sigma"].iloc[0]), float(row["sigma_err"].iloc[0])
            ratio = s / sy
            eratio = abs(ratio) * math.hypot(es / s, ey / sy)
            ratios.append(ratio)
            mark = "*" if bool(row["ordered"].iloc[0]) else " "
            cells.append(f"{f'{ratio:.3g}+-{eratio:.2g}{mark}':>13}")
        mono = "yes" if len(ratios) > 1 and all(np.diff(ratios) < 0) else "no"
        n_mono += mono == "yes"
        free = sigma_fits[(sigma_fits["law"] == law) & np.isclose(sigma_fits["phi"], phi)
                          & (sigma_fits["yield_source"] == "free")]
        held = sigma_fits[(sigma_fits["law"] == law) & np.isclose(sigma_fits["phi"], phi)
                          & (sigma_fits["yield_source"] == "quasistatic")]
        fit_text, inside, z, chi2, note = f"{'(no fit)':>34}", "-", math.nan, "", ""
        npts = "-"
        if not free.empty:
            f = free.iloc[0]
            y, lo, hi = float(f["yield"]), float(f["yield_lo"]), float(f["yield_hi"])
            fit_text = f"{y:10.3e} [{lo:10.3e}, {hi:10.3e}]"
            if math.isfinite(y):
                n_rows += 1
                contained = lo <= sy <= hi
                n_in += contained
                inside = "yes" if contained else "NO"
                z = (y - sy) / math.hypot(float(f["yield_stderr"]), ey)
                n_bias += abs(z) > 2
            note = str(f["reason"]) if isinstance(f["reason"], str) else ""
            chi2 = f"{float(f['chi2_red']):.2g}"
            npts = str(int(f["n_points"])) if math.isfinite(float(f["n_points"])) else "-"
        if not held.empty:
            chi2 += f"/{float(held.iloc[0]['chi2_red']):.2g}"
        print(f"{law:>9} {path_number(phi):>4} {sy:10.3e} {100 * ey / sy:5.1f} {' '.join(cells)}"
              f" {mono:>4} {fit_text:>34} {npts:>2} {inside:>3} {z:+6.1f} {chi2:>15}  {note}")
    print(f"ratio falling at every lower rate: {n_mono} of {len(qs)} curves; free-yield 95%"
          f" interval contains the quasi-static sigma_y: {n_in} of {n_rows} curves with a fit;"
          f" |z| > 2: {n_bias} of {n_rows}")


# --------------------------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="power1.5")
    parser.add_argument("--phi", type=float, default=0.85)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--soft-law", nargs="*", default=[],
                        help="laws at which item 3 is repeated (e.g. power5 piecewise)")
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS),
                        help="variants at the main state point (campaign always included)")
    parser.add_argument("--packings", type=Path, default=ROOT / "results/default/packings")
    parser.add_argument("--tables", type=Path, default=ROOT / "results/default/tables")
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/quasistatic_convergence"))
    parser.add_argument("--jobs", type=int, default=2, help="jobs at once")
    parser.add_argument("--reuse", action="store_true", help="keep finished runs of workdir")
    parser.add_argument("--make-packings", action="store_true",
                        help="build a missing packing under workdir (campaign recipe)")
    # the stop rule of the campaign's quasi-static runs unless given
    campaign = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["quasistatic"]
    parser.add_argument("--precision", type=float, default=campaign["precision"])
    parser.add_argument("--strain-steady-min", type=float,
                        default=campaign["strain_steady_min"])
    parser.add_argument("--strain-max", type=float, default=campaign["strain_max"])
    parser.add_argument("--strain-transient-min", type=float,
                        default=campaign["strain_transient_min"])
    parser.add_argument("--smoke", action="store_true", help="every job to strain 0.005 only")
    parser.add_argument("--skip-runs", action="store_true", help="item 4 only")
    parser.add_argument("--skip-tables", action="store_true", help="items 1-3 only")
    args = parser.parse_args()
    stop = {"precision": args.precision, "strain_steady_min": args.strain_steady_min,
            "strain_max": args.strain_max, "strain_transient_min": args.strain_transient_min,
            "chunk": 0.25}
    if args.smoke:
        stop |= {"strain_steady_min": 0.0, "strain_max": 0.005, "chunk": 0.005,
                 "strain_transient_min": 0.0}
        args.workdir = args.workdir / "smoke"
    print(header())
    print(f"# stop rule of every run: precision {stop['precision']:g}, strain_steady_min"
          f" {stop['strain_steady_min']:g}, strain_transient_min"
          f" {stop['strain_transient_min']:g}, strain_max {stop['strain_max']:g}, checks every"
          f" {stop['chunk']:g} strain; {args.jobs} job(s) at once"
          f"{'; SMOKE MODE' if args.smoke else ''}")
    summary, notes = [], []
    start = time.monotonic()
    if not args.skip_runs:
        variants = tuple(v for v in VARIANTS if v == "campaign" or v in args.variants)
        summary += state_point(args, args.law, variants, COMPARISONS, stop, notes)
        for law in args.soft_law:
            soft = tuple(c for c in COMPARISONS if c[2] in SOFT_VARIANTS)
            summary += state_point(args, law, SOFT_VARIANTS, soft, stop, notes)
    if not args.skip_tables:
        dynamic_route(args.tables)
    for note in notes:
        print(f"# note: {note}")
    print(f"\nsummary: {'; '.join(summary) if summary else 'no runs'};"
          f" wall {time.monotonic() - start:.0f} s")


if __name__ == "__main__":
    main()
