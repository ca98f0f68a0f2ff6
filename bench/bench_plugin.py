"""Throughput of the SPG plugin against stock LAMMPS styles on one N = 10,000 packing.

Usage: ``python bench/bench_plugin.py [--n 10000] [--steps 500] [--reps 5] [--strain 1e-5 1e-3]``
(serial).

One jammed-ish Hertz packing (phi = 0.80, radii uniform with std/mean = 0.2, random positions
relaxed by conjugate gradient) is sheared by three set-ups with the same neighbor settings:

- ``spg``: `pair_style spg power 1.5` + `fix spg/overdamped shear yes` (+ `fix deform ... remap v`);
- ``granular+viscous``: `pair_style granular` Hertz (k = 4/3 E*, no damping, no tangential
  force) + `fix nve/sphere` + `fix viscous` with the same drag coefficient 1/M
  (+ `fix deform ... remap x`), inertial, so its time step is far smaller;
- ``granular+brownian``: the same pair style + `fix brownian ... rng none` (explicit overdamped
  Euler without noise) (+ `fix deform ... remap x`).

All three shear by the same strain per step (default 1e-5: eta_s gdot / E* ~ 1e-7 at the
overdamped stability bound, the slow runs that dominate the campaign's cost), so that the
neighbor lists are rebuilt about as often. The repetitions are interleaved (each set-up runs
once per round) and the medians are printed, in particle-steps per second from LAMMPS's loop
time, with LAMMPS's timing split of the last repetition.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import tempfile
from pathlib import Path

import numpy as np

from analysis.lammps_plugin import open_lammps

PHI = 0.80
CV = 0.2
MOBILITY = 0.01 / (6.0 * np.pi)  # f_phi / (6 pi R eta_s), R = 1
COMMON = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
comm_modify vel yes
read_data {data}
change_box all triclinic
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
thermo_modify norm no
"""
SETUPS = {
    "spg": """
pair_style spg power 1.5
pair_coeff * *
fix prep all spg/overdamped
run 0
unfix prep
fix shear all deform 1 xy erate $({strain}/dt) remap v
fix flow all spg/overdamped shear yes
""",
    "granular+viscous": """
pair_style granular
pair_coeff * * hertz {k!r} 0.0 damping velocity tangential linear_nohistory 0.0 0.0
timestep 1e-3
fix shear all deform 1 xy erate $({strain}/dt) remap x
fix move all nve/sphere
fix drag all viscous {gamma!r}
""",
    "granular+brownian": """
pair_style granular
pair_coeff * * hertz {k!r} 0.0 damping velocity tangential linear_nohistory 0.0 0.0
timestep {dt_overdamped!r}
fix shear all deform 1 xy erate $({strain}/dt) remap x
fix flow all brownian 1.0 12345 gamma_t {gamma!r} rng none
""",
}


def write_packing(path: Path, n: int, seed: int) -> Path:
    """Random polydisperse spheres at volume fraction PHI, written as a sphere data file."""
    rng = np.random.default_rng(seed)
    half = np.sqrt(3.0) * CV
    radii = rng.uniform(1.0 - half, 1.0 + half, n)
    radii /= radii.mean()
    side = float((np.sum(4.0 / 3.0 * np.pi * radii**3) / PHI) ** (1.0 / 3.0))
    x = rng.uniform(0.0, side, (n, 3)).tolist()
    diameters = (2.0 * radii).tolist()
    lines = [f"random packing phi={PHI}", "", f"{n} atoms", "1 atom types", ""]
    lines += [f"0 {side!r} {a}lo {a}hi" for a in "xyz"]
    lines += ["", "Atoms # sphere", ""]
    lines += [
        f"{k + 1} 1 {diameters[k]!r} 1.0 {x[k][0]!r} {x[k][1]!r} {x[k][2]!r}" for k in range(n)
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def relax(raw: Path, out: Path) -> Path:
    """Conjugate-gradient relaxation with Hertz contacts; the result as a data file."""
    lmp = open_lammps()
    try:
        lmp.commands_string(f"""
            units lj
            atom_style sphere
            read_data {raw}
            pair_style spg power 1.5
            pair_coeff * *
            neighbor 0.3 bin
            min_style cg
            minimize 0 1e-8 600 6000
            write_data {out} nocoeff
            """)
    finally:
        lmp.close()
    return out


def cpu_model() -> str:
    """The CPU model name (Linux), or the machine type."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def load() -> str:
    """The system load averages, to judge the spread of the timings."""
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def lammps_version() -> str:
    """Version of the LAMMPS library the plugin runs in."""
    lmp = open_lammps()
    try:
        return str(lmp.version())
    finally:
        lmp.close()


def timing_split(log: Path) -> dict[str, float]:
    """Percent of the loop time per LAMMPS section, from the last breakdown in the log."""
    text = log.read_text()
    block = text[text.rindex("MPI task timing breakdown") :]
    split = {}
    for name in ("Pair", "Neigh", "Comm", "Modify", "Output", "Other"):
        m = re.search(rf"^{name}\s*\|.*\|\s*([\d.]+)\s*$", block, re.MULTILINE)
        if m:
            split[name] = float(m.group(1))
    return split


def loop_time(log: Path) -> float:
    """Loop time in seconds of the last run in the log."""
    return float(re.findall(r"Loop time of ([\d.eE+-]+)", log.read_text())[-1])


def benchmark(data: Path, folder: Path, strain: float, steps: int, reps: int, n: int) -> dict:
    """Interleaved repetitions of the three set-ups at one strain per step.

    Returns
    -------
    dict
        Per set-up: particle-steps per second of each repetition, time step, neighbor-list
        builds over the last repetition and the timing split (percent) of the last repetition.
    """
    params = {"data": data, "k": 4.0 / 3.0, "gamma": 1.0 / MOBILITY, "strain": strain}
    instances, logs = {}, {}
    try:
        for name, commands in SETUPS.items():
            logs[name] = folder / f"{name}-{strain:g}.log"
            lmp = open_lammps(["-screen", "none", "-log", str(logs[name])])
            instances[name] = lmp
            lmp.commands_string(COMMON.format(**params))
            if name == "granular+brownian":
                # the same explicit Euler step as spg: its stiffness bound
                params["dt_overdamped"] = float(instances["spg"].extract_global("dt"))
            lmp.commands_string(commands.format(**params))
            lmp.command("run 20")  # warm-up: first neighbor lists, caches
        out = {name: {"rates": []} for name in SETUPS}
        for _ in range(reps):
            for name, lmp in instances.items():
                lmp.command(f"run {steps}")
                out[name]["rates"].append(n * steps / loop_time(logs[name]))
        for name, lmp in instances.items():
            text = logs[name].read_text()
            out[name]["dt"] = lmp.extract_global("dt")
            out[name]["builds"] = int(re.findall(r"Neighbor list builds = (\d+)", text)[-1])
            out[name]["split"] = timing_split(logs[name])
    finally:
        for lmp in instances.values():
            lmp.close()
    return out


def report(out: dict, strain: float) -> None:
    """Print the table of one benchmark."""
    print(f"strain per step {strain:g} in every set-up")
    print(f"{'set-up':<20}{'median p-steps/s':>18}{'min':>11}{'max':>11}{'rel.':>7}{'dt':>10}"
          f"{'nbr builds':>11}   timing split of the last repetition (% of loop)")
    base = statistics.median(out["spg"]["rates"])
    for name, o in out.items():
        r = o["rates"]
        split = "  ".join(f"{k} {v:.1f}" for k, v in o["split"].items())
        print(f"{name:<20}{statistics.median(r):>18.4g}{min(r):>11.4g}{max(r):>11.4g}"
              f"{statistics.median(r) / base:>7.3f}{o['dt']:>10.4g}{o['builds']:>11d}   {split}")
    print()


def main() -> None:
    """Build the packing, run the interleaved repetitions, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--strain", type=float, nargs="+", default=[1e-5, 1e-3],
                        help="shear strain per step (one benchmark per value)")
    args = parser.parse_args()

    print(f"SPG plugin benchmark: N = {args.n}, phi = {PHI}, radii std/mean = {CV}, Hertz; "
          f"{args.steps} steps x {args.reps} interleaved repetitions per set-up, serial")
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; python {platform.python_version()}, "
          f"LAMMPS {lammps_version()}")
    print("neighbor skin 0.3 bin, rebuild check every step, comm_modify vel yes in every set-up;")
    print("p-steps/s = N x steps / LAMMPS loop time; rel. = median relative to spg")
    print(f"load average at start (1, 5, 15 min): {load()}\n")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        data = relax(write_packing(folder / "random.data", args.n, args.seed),
                     folder / "packing.data")
        for strain in args.strain:
            out = benchmark(data, folder, strain, args.steps, args.reps, args.n)
            report(out, strain)
    print(f"load average at end (1, 5, 15 min): {load()}")
    print(f"At equal shear rate the inertial granular+viscous set-up needs "
          f"{out['spg']['dt'] / out['granular+viscous']['dt']:.3g} times more steps per strain "
          "unit: its time step is bounded by the damping time m / gamma, not by the contacts.")


if __name__ == "__main__":
    main()
