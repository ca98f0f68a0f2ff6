"""The adaptive step (integrator adaptive) against the fixed steps at low shear rates.

Usage (from the repository, after the default campaign has made the packings, moduli and
quasi-static runs of the state points below: ``make run``, or only them, as the script says
when they are missing)::

    .venv/bin/python bench/bench_lowrate.py > bench/bench_lowrate.out

For each state point (power1.5 at phi = 0.80, power5 at phi = 0.70), from seed 1's packing
of the default campaign (N = 200):

1. a start state: the adaptive step at eta_s gdot / G = 1e-5 for 1.5 strain units from the
   packing;
2. from it, at eta_s gdot / G = 1e-5, 1e-6 and 1e-7, each variant at the campaign's
   settings (config/config.yaml): ``euler`` (dt_safety x the stability bound), ``implicit``
   (G dt = dt_implicit), both capped by strain_step_max / gdot, and ``adaptive``
   (shear.adapt_tol, its steps capped by the same strain, the samples every strain_sample).
   Core-seconds per strain unit are CPU seconds of the run over its strain. The adaptive runs
   and the fixed steps' runs at 1e-5 (and the cheaper fixed step at 1e-6) go long enough for
   a steady mean: sigma_xy, N1, N2 (units of G) after the first third, with block-averaged
   standard errors (analysis.steady.block_sem). The others, marked "short", run a few
   hundredths of a strain unit: their cost per strain unit, not their stress;
3. the quasi-static stage's cost per strain unit on the same packing: CPU seconds of the
   campaign run's LAMMPS loops (its log) over the strain it reached;
4. the adaptive step a decade lower, at 1e-8 (its cost only, over 0.5 strain units), and by
   rate its steps per strain unit, rejected tries (a fraction of the accepted steps) and CG
   iterations per linear solve: which part of its cost keeps growing as the rate falls;
5. at N = 9600 (the start state replicated 4 x 4 x 3, power5 at 0.70 only): adaptive (over
   0.02 strain units) and implicit (0.005) at 1e-7, core-seconds per strain unit.

Equivalence at 1e-5 and 1e-6 (adaptive against the best fixed step with a steady mean):
|difference| <= 3% of the fixed step's value + 2 combined standard errors, for each of
sigma, N1, N2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_integrator import setup as integrator_setup  # noqa: E402
from quasistatic_stage import loop_cpu_seconds  # noqa: E402

from analysis import grid  # noqa: E402
from analysis.io import read_timeseries  # noqa: E402
from analysis.lammps_plugin import open_lammps  # noqa: E402
from analysis.provenance import cpu_model  # noqa: E402
from analysis.steady import block_sem  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STATE_POINTS = [("power1.5", "power 1.5", 0.80), ("power5", "power 5", 0.70)]
RATES_G = [1e-5, 1e-6, 1e-7]
START_STRAIN = 1.5
#: strain of the long runs (a steady mean) per rate, and of the short ones (cost only)
LONG_STRAIN = {1e-5: 3.0, 1e-6: 2.0, 1e-7: 1.0}
SHORT_STRAIN = 0.02
#: a decade below the lowest rate, the adaptive step alone (its cost only, over LOWEST_STRAIN):
#: where its cost per strain unit goes as the rate falls further
LOWEST_RATE_G = 1e-8
LOWEST_STRAIN = 0.5
#: N = 9600 at 1e-7: the adaptive step over LARGE_STRAIN (its first 0.005 strain units are
#: the transient from the 1e-5 start), the implicit one over a quarter of SHORT_STRAIN
LARGE_STRAIN = 0.02
NEIGHBOR_SKIN = {"euler": 0.3, "implicit": 0.45, "adaptive": 0.45}  # as in.shear
SHEAR = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["shear"]


@dataclass
class Run:
    """One variant's run: its cost and, for a long run, its stress series."""

    name: str
    rate_g: float
    strain: float
    seconds: float  # CPU seconds
    steps: int
    stress: np.ndarray | None  # (samples, 3): sigma_xy, N1, N2 in units of G
    rejected: int = 0  # the adaptive step's rejected tries
    cg_per_solve: float = float("nan")  # CG iterations per linear solve (implicit, adaptive)

    @property
    def per_strain(self) -> float:
        return self.seconds / self.strain

    def mean_sem(self, k: int) -> tuple[float, float]:
        values = self.stress[self.stress.shape[0] // 3:, k]
        return float(values.mean()), block_sem(values)[0]


def machine_line() -> str:
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    cpu = cpu_model()
    return (f"date {datetime.now(UTC):%Y-%m-%d %H:%M} UTC; {cpu}, nproc {os.cpu_count()}, "
            f"load average {load}; one core per run")


def campaign_files(project: Path, key: str, phi: float) -> dict[str, Path]:
    results = project / "results" / "default"
    at = {"law": key, "phi": phi, "seed": 1}
    return {
        "packing": results / grid.path(grid.PACKING, **at),
        "modulus": results / grid.path(grid.MODULUS, **at),
        "quasistatic": results / grid.path(grid.QS_DIR, **at) / "stress.h5",
        "quasistatic_log": project / "logs" / "default" / grid.path(grid.QS_DIR, **at)
        / "lammps.log",
    }


def require(project: Path) -> None:
    missing = [path for key, _, phi in STATE_POINTS
               for path in campaign_files(project, key, phi).values() if not path.is_file()]
    if missing:
        targets = [str(p.relative_to(project)) for p in missing if "logs" not in p.parts]
        sys.exit("bench/bench_lowrate.py starts from the default campaign's seed-1 packings, "
                 "moduli and quasi-static runs, and these are missing:\n  "
                 + "\n  ".join(str(p.relative_to(project)) for p in missing)
                 + "\nMake them first (Snakemake builds only them and what they need):\n  "
                 + ".venv/bin/snakemake --cores 2 " + " ".join(targets)
                 + "\nor run the whole default campaign with `make run`.")


def setup(lmp, law: str, data: Path, skin: float, replicate: bool = False) -> None:
    """bench_integrator's set-up (triclinic), with the neighbour skin of the integrator and
    (``replicate``) the packing replicated 4 x 4 x 3."""
    integrator_setup(lmp, law, data, triclinic=True)
    lmp.command(f"neighbor {skin} bin")
    if replicate:
        lmp.command("replicate 4 4 3")


def shear_run(name: str, law: str, data: Path, modulus: float, rate_g: float, strain: float,
              out: Path, *, long: bool, replicate: bool = False, write: Path | None = None) -> Run:
    """One run from ``data``: its CPU seconds and (``long``) its stress samples."""
    integrator = name
    rate = rate_g * modulus
    strain_step_max = SHEAR["strain_step_max"]
    lmp = open_lammps()
    try:
        setup(lmp, law, data, NEIGHBOR_SKIN[integrator], replicate)
        samples = out / f"{name}_{rate_g:g}.txt"
        if integrator == "adaptive":
            lmp.commands_string(f"""
                timestep {min(SHEAR['dt_implicit'] / modulus, strain_step_max / rate)!r}
                variable tilt_rate equal {rate!r}*ly
                variable dtilt equal v_tilt_rate*f_move[3]
                fix shear all deform 1 xy variable v_dtilt v_tilt_rate remap v flip yes
                fix move all spg/overdamped shear yes fphi {SHEAR['fphi']} integrator implicit &
                    adapt {SHEAR['adapt_tol']!r} dtmax {strain_step_max / rate!r} &
                    sample {SHEAR['strain_sample'] / rate!r}
                variable t equal time
                fix stop all halt 1 v_t >= {strain / rate * (1 - 1e-12)!r} error continue &
                    message no
                """)
            if long:
                # the steps that end on a sample, as in.shear prints them
                lmp.command(f'fix out all spg/sample f_move[4] "1 $(v_sxy:%.17g) '
                            f'$(v_n1:%.17g) $(v_n2:%.17g)" file {samples} screen no')
            steps_cmd = "run 1000000000 post no"
        else:
            if integrator == "euler":
                lmp.commands_string(f"fix probe all spg/overdamped safety 1 fphi {SHEAR['fphi']}"
                                    "\nrun 0 post no")
                dt = min(SHEAR["dt_safety"] * lmp.extract_fix("probe", 0, 0),
                         strain_step_max / rate)
                lmp.command("unfix probe")
            else:
                dt = min(SHEAR["dt_implicit"] / modulus, strain_step_max / rate)
            steps = int(round(strain / (rate * dt)))
            every = max(1, int(round(SHEAR["strain_sample"] / (rate * dt))))
            lmp.commands_string(f"""
                timestep {dt!r}
                fix shear all deform 1 xy erate {rate!r} remap v flip yes
                fix move all spg/overdamped shear yes fphi {SHEAR['fphi']} integrator {integrator}
                """)
            if long:
                lmp.command(f'fix out all print {every} "1 $(v_sxy:%.17g) $(v_n1:%.17g) '
                            f'$(v_n2:%.17g)" file {samples} screen no')
            steps_cmd = f"run {steps} post no"
        start = time.process_time()
        lmp.command(steps_cmd)
        seconds = time.process_time() - start
        steps = int(lmp.get_thermo("step"))
        done = lmp.get_thermo("time") * rate
        cg_per_solve = lmp.extract_fix("move", 0, 1, 0) if integrator != "euler" else np.nan
        rejected = int(lmp.extract_fix("move", 0, 1, 6)) if integrator == "adaptive" else 0
        if write is not None:
            lmp.command(f"write_data {write}")
    finally:
        lmp.close()
    stress = None
    if long:
        rows = np.loadtxt(samples, ndmin=2)
        stress = rows[rows[:, 0] > 0.5, 1:] / modulus
    return Run(name, rate_g, done, seconds, steps, stress, rejected, cg_per_solve)


def quasistatic_per_strain(files: dict[str, Path]) -> float:
    frame, _ = read_timeseries(files["quasistatic"])
    return loop_cpu_seconds(files["quasistatic_log"]) / float(frame["strain"].max())


def fmt(mean_sem: tuple[float, float]) -> str:
    return f"{mean_sem[0]:+.4f}+-{mean_sem[1]:.4f}"


def equivalent(a: Run, b: Run) -> tuple[bool, list[float]]:
    """|a - b| <= 0.03 |b| + 2 sqrt(sem_a^2 + sem_b^2) for sigma, N1, N2; the margins used."""
    ok, used = True, []
    for k in range(3):
        (ma, sa), (mb, sb) = a.mean_sem(k), b.mean_sem(k)
        bound = 0.03 * abs(mb) + 2.0 * np.hypot(sa, sb)
        used.append(abs(ma - mb) / bound)
        ok &= abs(ma - mb) <= bound
    return ok, used


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--project", type=Path, default=ROOT,
                        help="the folder whose results/default the runs start from")
    args = parser.parse_args()
    require(args.project)
    print("# the adaptive step against the fixed steps at low rates (bench/bench_lowrate.py)")
    print(f"# {machine_line()}")
    print(f"# config/config.yaml: dt_safety {SHEAR['dt_safety']}, dt_implicit "
          f"{SHEAR['dt_implicit']}, adapt_tol {SHEAR['adapt_tol']}, strain_step_max "
          f"{SHEAR['strain_step_max']}; N = 200 (seed 1) and 9600 (replicated 4x4x3)")
    print("# s/strain: CPU seconds per strain unit; short: a run of "
          f"{SHORT_STRAIN} strain units, its cost only")
    summary: dict[str, dict[str, float]] = {}
    out = Path(tempfile.mkdtemp(prefix="bench_lowrate_"))
    for key, law, phi in STATE_POINTS:
        files = campaign_files(args.project, key, phi)
        modulus = json.loads(files["modulus"].read_text())["G"]
        print(f"\n{key} phi={phi:.2f} (G = {modulus:.4g} E*)")
        start = out / f"start_{key}.data"
        first = shear_run("adaptive", law, files["packing"], modulus, 1e-5, START_STRAIN, out,
                          long=False, write=start)
        print(f"  start state: adaptive at 1e-5 for {first.strain:.2f} strain units "
              f"({first.seconds:.1f} s)")
        print("     rate   variant        strain  steps    s/strain            sigma/G"
              "              N1/G              N2/G")
        runs: dict[tuple[str, float], Run] = {}
        for rate_g in RATES_G:
            for name in ("euler", "implicit", "adaptive"):
                # a fixed step runs long at 1e-5, and the cheaper one at 1e-6 (known from
                # euler's and implicit's costs at 1e-5); the others short
                fixed_cheaper = (min(("euler", "implicit"),
                                     key=lambda n: runs[n, 1e-5].per_strain)
                                 if rate_g != 1e-5 else None)
                long = (name == "adaptive" or rate_g == 1e-5
                        or (rate_g == 1e-6 and name == fixed_cheaper))
                strain = LONG_STRAIN[rate_g] if long else SHORT_STRAIN
                run = shear_run(name, law, start, modulus, rate_g, strain, out, long=long)
                runs[name, rate_g] = run
                stress = ("   ".join(fmt(run.mean_sem(k)) for k in range(3)) if long
                          else "(short)")
                print(f"  {rate_g:7.0e}   {name:9s} {run.strain:10.3f} {run.steps:6d} "
                      f"{run.per_strain:11.3g}   {stress}", flush=True)
        for rate_g in (1e-5, 1e-6):
            fixed = [runs[n, rate_g] for n in ("euler", "implicit")
                     if runs[n, rate_g].stress is not None]
            best = min(fixed, key=lambda r: r.per_strain)
            ok, used = equivalent(runs["adaptive", rate_g], best)
            print(f"  {rate_g:.0e}: adaptive against {best.name} (|difference| / (3% + 2 "
                  f"combined errors): " + ", ".join(f"{u:.2f}" for u in used) + ") "
                  + ("EQUIVALENT" if ok else "DIFFERS"))
        runs["adaptive", LOWEST_RATE_G] = shear_run("adaptive", law, start, modulus,
                                                    LOWEST_RATE_G, LOWEST_STRAIN, out,
                                                    long=False)
        print("  the adaptive step by rate (its runs above; 1e-8 over "
              f"{LOWEST_STRAIN} strain units):")
        print("     rate   steps/strain   rejected   CG/solve   s/strain")
        for rate_g in (*RATES_G, LOWEST_RATE_G):
            run = runs["adaptive", rate_g]
            print(f"  {rate_g:7.0e}   {run.steps / run.strain:12.0f}   "
                  f"{run.rejected / max(run.steps, 1):8.1%}   {run.cg_per_solve:8.1f}   "
                  f"{run.per_strain:8.3g}")
        qs = quasistatic_per_strain(files)
        best7 = min(runs["euler", 1e-7].per_strain, runs["implicit", 1e-7].per_strain)
        ad5, ad7 = runs["adaptive", 1e-5].per_strain, runs["adaptive", 1e-7].per_strain
        print(f"  quasi-static stage (its campaign run): {qs:.3g} s/strain")
        print(f"  at 1e-7: best fixed / adaptive {best7 / ad7:.3g}x; adaptive 1e-7 / 1e-5 "
              f"{ad7 / ad5:.3g}; adaptive 1e-7 / quasi-static {ad7 / qs:.3g}")
        summary[key] = {"x": best7 / ad7, "u": ad7 / ad5, "p": ad7 / qs}
        if key == "power5":
            rate_g = 1e-7
            large = {name: shear_run(name, law, start, modulus, rate_g, strain, out,
                                     long=False, replicate=True)
                     for name, strain in (("implicit", SHORT_STRAIN / 4),
                                          ("adaptive", LARGE_STRAIN))}
            gain = large["implicit"].per_strain / large["adaptive"].per_strain
            small = runs["implicit", rate_g].per_strain / runs["adaptive", rate_g].per_strain
            print(f"  N = 9600 at 1e-7: implicit {large['implicit'].per_strain:.3g} s/strain "
                  f"(over {SHORT_STRAIN / 4} strain units), adaptive "
                  f"{large['adaptive'].per_strain:.3g} s/strain (over {LARGE_STRAIN}, "
                  f"{large['adaptive'].steps} steps): {gain:.3g}x (N = 200: {small:.3g}x)")
    p15, p5 = summary["power1.5"], summary["power5"]
    print("\nlow-rate cost per strain unit at 1e-7, adaptive vs best fixed step: "
          f"power1.5 phi=0.80 {p15['x']:.3g}x, power5 phi=0.70 {p5['x']:.3g}x; "
          f"adaptive 1e-7 / 1e-5: power1.5 {p15['u']:.3g}, power5 {p5['u']:.3g}; "
          f"adaptive 1e-7 / quasi-static: power1.5 {p15['p']:.3g}, power5 {p5['p']:.3g}")


if __name__ == "__main__":
    main()
