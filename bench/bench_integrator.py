"""Linearly implicit Euler (`integrator implicit`) against forward Euler in steady shear.

Usage (from the repository, after the default campaign's packings and moduli of the state
points below are made: ``make run``, or only them, as the script says when they are missing)::

    .venv/bin/python bench/bench_integrator.py > bench/bench_integrator.out

For each state point (law, phi) of the issue, from seed 1's packing of the default campaign:

1. pre-shear at eta_s gdot / G = 1e-3 for 1.5 strain units (forward Euler, dt = 0.5 x the
   stability bound, renewed every 0.05 strain units), which gives a steady start state;
2. from it, at eta_s gdot / G = 1e-4, the same strain with every variant:

   - ``reference``: forward Euler at a quarter of the campaign's ``dt_safety`` (0.125);
   - ``euler``: forward Euler at ``dt_safety`` (0.5), what the campaign runs today;
   - ``implicit``: `integrator implicit` at the campaign's step, G dt / eta_s =
     ``dt_implicit``, ``implicit/2`` at half of it (the accuracy check) and ``implicit*2`` at
     twice it (what a larger step would cost in accuracy);

   every step capped by ``strain_step_max`` (1e-3) / gdot, and the neighbour skin per
   integrator (0.3, implicit 0.45), as in in.shear. Steady sigma_xy,
   N1, N2 (in units of G) are averaged after the first sixth of the strain, with block-averaged
   standard errors (analysis.steady.block_sem); each is compared with the reference's by
   z = difference / combined standard error (equal: |z| <= 2; of the 45 comparisons, two
   or so beyond 2 are expected by chance alone);
3. wall seconds per strain unit of the variants' loops at N = 200 (from step 2) and at
   N = 9600 (the steady state replicated 4 x 4 x 3, ``--large-steps`` steps per variant, each
   at the time step it takes at N = 200).

The speed-up at equal accuracy is euler's wall time per strain unit over that of the
integrator the campaign selects for the law (``shear.law_integrator`` of config/config.yaml;
1.00 where it keeps forward Euler).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml

from analysis import grid
from analysis.lammps_plugin import open_lammps
from analysis.steady import block_sem

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results" / "default"
STATE_POINTS = [("power5", "power 5", 0.70), ("piecewise", "piecewise", 0.70),
                ("power1.5", "power 1.5", 0.80)]
PRESHEAR_RATE_G, RATE_G = 1e-3, 1e-4
NEIGHBOR_SKIN = {"euler": 0.3, "implicit": 0.45}  # as in.shear sets it per integrator


@dataclass
class Run:
    """One variant's run at eta_s gdot / G = 1e-4: its step, loop time and stress series."""

    name: str
    dt: float
    steps: int
    seconds: float
    cg_iterations: float
    stress: np.ndarray  # (samples, 3): sigma_xy, N1, N2 in units of G

    def mean_sem(self, k: int) -> tuple[float, float]:
        """Mean and block standard error of column k after the first sixth of the run."""
        values = self.stress[self.stress.shape[0] // 6:, k]
        return float(values.mean()), block_sem(values)[0]


def machine_line() -> str:
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"date {datetime.now(UTC):%Y-%m-%d %H:%M} UTC; machine {platform.machine()}, "
            f"nproc {os.cpu_count()}, load average {load}; one core per run")


def setup(lmp, law: str, data: Path, *, triclinic: bool) -> None:
    """Read a packing into ``lmp`` with pair spg ``law`` and the virial pressure ``c_pv``."""
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        boundary p p p
        atom_modify map array
        pair_style spg {law}
        read_data {data}
        {"change_box all triclinic" if triclinic else ""}
        pair_coeff * *
        neigh_modify delay 0 every 1 check yes
        compute pv all pressure NULL virial
        variable sxy equal -c_pv[4]
        variable n1 equal -(c_pv[1]-c_pv[2])
        variable n2 equal -(c_pv[2]-c_pv[3])
        thermo 0
        """)


def time_step(lmp, integrator: str, factor: float, modulus: float, rate: float,
              strain_step_max: float) -> float:
    """The step in.shear takes, at most strain_step_max / rate: euler, factor x the stability
    bound (f_ID); implicit, factor x eta_s / G."""
    if integrator == "implicit":
        return min(factor / modulus, strain_step_max / rate)
    lmp.commands_string("fix probe all spg/overdamped safety 1 fphi 0.01\nrun 0 post no")
    bound = lmp.extract_fix("probe", 0, 0)
    lmp.command("unfix probe")
    return min(factor * bound, strain_step_max / rate)


def shear(lmp, integrator: str, dt: float, rate: float, steps: int, every: int | None,
          samples: Path | None) -> float:
    """Shear ``steps`` steps at ``rate``; the loop's wall seconds."""
    lmp.commands_string(f"""
        neighbor {NEIGHBOR_SKIN[integrator]} bin
        timestep {dt!r}
        fix shear all deform 1 xy erate {rate!r} remap v flip yes
        fix move all spg/overdamped shear yes fphi 0.01 safety 1.0 integrator {integrator}
        """)
    if samples is not None:
        lmp.command(f"fix avg all ave/time {every} 1 {every} v_sxy v_n1 v_n2 file {samples}")
    start = time.perf_counter()
    lmp.command(f"run {steps} post no")
    return time.perf_counter() - start


def packing_file(key: str, phi: float) -> Path:
    """Seed 1's packing of the default campaign at (law, phi)."""
    return RESULTS / grid.path(grid.PACKING, law=key, seed=1, phi=phi)


def modulus_file(key: str, phi: float) -> Path:
    """The default campaign's modulus G (seed mean of its statics) at (law, phi)."""
    return RESULTS / grid.path(grid.MODULUS, law=key, phi=phi)


def require_campaign_files() -> None:
    """Stop at once, saying what to run, unless the default campaign's files it starts from
    (packing and modulus of every state point) are there, as on a fresh clone they are not."""
    needed = [f(key, phi) for key, _, phi in STATE_POINTS for f in (modulus_file, packing_file)]
    missing = [str(path.relative_to(ROOT)) for path in needed if not path.is_file()]
    if missing:
        sys.exit(
            "bench/bench_integrator.py starts from the default campaign's packings (seed 1) and "
            "moduli at its state points, and these are missing:\n  " + "\n  ".join(missing)
            + "\nMake them first, from the repository (Snakemake builds only them and what "
            "they need):\n  .venv/bin/snakemake --cores 2 " + " ".join(missing)
            + "\nor run the whole default campaign with `make run`."
        )


def preshear(key: str, law: str, phi: float, modulus: float, out: Path, strain_step_max: float,
             strain: float = 1.5) -> Path:
    """The steady state at eta_s gdot / G = 1e-3, written to a data file."""
    lmp = open_lammps()
    try:
        setup(lmp, law, packing_file(key, phi), triclinic=True)
        rate = PRESHEAR_RATE_G * modulus
        done = 0.0
        while done < strain - 1e-9:
            dt = time_step(lmp, "euler", 0.5, modulus, rate, strain_step_max)
            steps = int(np.ceil(0.05 / (rate * dt)))
            shear(lmp, "euler", dt, rate, steps, None, None)
            lmp.commands_string("unfix move\nunfix shear")
            done += steps * dt * rate
        path = out / f"steady_{key}.data"
        lmp.command(f"write_data {path}")
        return path
    finally:
        lmp.close()


def variant_run(name: str, integrator: str, safety: float, law: str, data: Path, modulus: float,
                strain: float, strain_step_max: float, out: Path) -> Run:
    lmp = open_lammps()
    try:
        setup(lmp, law, data, triclinic=False)
        rate = RATE_G * modulus
        dt = time_step(lmp, integrator, safety, modulus, rate, strain_step_max)
        steps = int(round(strain / (rate * dt)))
        every = max(1, int(round(0.01 / (rate * dt))))
        samples = out / f"{name.replace('/', '_')}.txt"
        seconds = shear(lmp, integrator, dt, rate, steps, every, samples)
        iterations = lmp.extract_fix("move", 0, 1, 0) if integrator == "implicit" else 0.0
    finally:
        lmp.close()
    stress = np.loadtxt(samples)[:, 1:] / modulus
    return Run(name, dt, steps, seconds, iterations, stress)


def large_seconds_per_step(law: str, data: Path, integrator: str, dt: float, rate: float,
                           steps: int) -> float:
    """Loop seconds per step of the steady state replicated 4 x 4 x 3 (N = 9600)."""
    lmp = open_lammps()
    try:
        setup(lmp, law, data, triclinic=False)
        lmp.command("replicate 4 4 3")
        shear(lmp, integrator, dt, rate, steps // 5, None, None)    # warm-up
        lmp.commands_string("unfix move\nunfix shear")
        return shear(lmp, integrator, dt, rate, steps, None, None) / steps
    finally:
        lmp.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--strain", type=float, default=30.0, help="strain of each variant at 1e-4")
    parser.add_argument("--large-steps", type=int, default=500,
                        help="steps per variant at N = 9600")
    args = parser.parse_args()
    require_campaign_files()

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    shear_cfg = config["shear"]
    dt_safety, dt_implicit = shear_cfg["dt_safety"], shear_cfg["dt_implicit"]
    strain_step_max = shear_cfg["strain_step_max"]
    selected = {key: shear_cfg["law_integrator"].get(key, shear_cfg["integrator"])
                for key, _, _ in STATE_POINTS}
    print(machine_line())
    print(f"config/config.yaml: dt_safety {dt_safety}, dt_implicit {dt_implicit}, "
          f"strain_step_max {strain_step_max}, integrator per law {selected}")
    print(f"steady shear at eta_s gdot/G = {RATE_G:g} after {PRESHEAR_RATE_G:g} for 1.5 strain "
          f"units; {args.strain:g} strain units per variant, averages after the first sixth; "
          f"N = 200 (seed 1) and 9600 (replicated 4x4x3)")
    variants = [("reference", "euler", dt_safety / 4), ("euler", "euler", dt_safety),
                ("implicit", "implicit", dt_implicit), ("implicit/2", "implicit", dt_implicit / 2),
                ("implicit*2", "implicit", 2 * dt_implicit)]
    speedups = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for key, law, phi in STATE_POINTS:
            modulus = json.loads(modulus_file(key, phi).read_text())["G"]
            data = preshear(key, law, phi, modulus, out, strain_step_max)
            runs = [variant_run(name, integ, safety, law, data, modulus, args.strain,
                                strain_step_max, out) for name, integ, safety in variants]
            print(f"\n{key} phi={phi:.2f} (G = {modulus:.4g} E*)")
            print(f"  {'variant':11s} {'G dt':>8s} {'steps':>8s} {'CG it':>6s} {'s/strain':>9s}"
                  f"  {'sigma/G':>17s} {'N1/G':>17s} {'N2/G':>17s}   z vs reference")
            ref = runs[0]
            for run in runs:
                cells, zs = [], []
                for k in range(3):
                    mean, sem = run.mean_sem(k)
                    rmean, rsem = ref.mean_sem(k)
                    cells.append(f"{mean:8.4f}+-{sem:.4f}")
                    zs.append((mean - rmean) / np.hypot(sem, rsem) if run is not ref else 0.0)
                verdict = "" if run is ref else (" equal" if max(map(abs, zs)) <= 2 else " DIFFERS")
                print(f"  {run.name:11s} {modulus * run.dt:8.3g} {run.steps:8d} "
                      f"{run.cg_iterations:6.1f} {run.seconds / args.strain:9.3f}  "
                      + " ".join(cells) + "   " + " ".join(f"{z:+.2f}" for z in zs) + verdict)
            print("  (z: difference / combined standard error; equal: every |z| <= 2)")
            rate = RATE_G * modulus
            large = {}
            for run, (name, integ, _) in zip(runs[1:3], variants[1:3], strict=True):
                per_step = large_seconds_per_step(law, data, integ, run.dt, rate, args.large_steps)
                large[name] = per_step / (rate * run.dt)
            small = {run.name: run.seconds / args.strain for run in runs}
            print(f"  wall s per strain unit, euler / implicit: N = 200 {small['euler']:.3g} / "
                  f"{small['implicit']:.3g} = {small['euler'] / small['implicit']:.2f}x; "
                  f"N = 9600 {large['euler']:.3g} / {large['implicit']:.3g} = "
                  f"{large['euler'] / large['implicit']:.2f}x")
            speedups[key] = (small["euler"] / small[selected[key]] if selected[key] == "implicit"
                             else 1.0)
    print("\nspeed-up per strain unit at equal accuracy: "
          f"power5 phi=0.70 {speedups['power5']:.2f}, "
          f"piecewise phi=0.70 {speedups['piecewise']:.2f}, "
          f"power1.5 phi=0.80 {speedups['power1.5']:.2f}")


if __name__ == "__main__":
    main()
