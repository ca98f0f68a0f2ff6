"""Throughput of pair spg + fix spg/overdamped against the stock-LAMMPS route, one packing.

Usage (from the repository, with the plugin built)::

    .venv/bin/python bench/bench_plugin.py [--n 10000] [--steps 500] [--reps 5] \
        > bench/bench_plugin.out

One Hertz packing (N spheres, phi = 0.80, radii uniform with std/mean = 0.2, random positions
relaxed by conjugate gradient) is built once. Then every configuration below runs once per
round, rounds interleaved (``--reps`` of them), each run a fresh `lmp` process (``mpirun -np 2``
for the two-rank ones) that reads the packing, warms up and times ``--steps`` steps; medians
over the rounds are printed.

- ``stock``: `pair_style granular` Hertz (k = 4/3 E*, no damping, no tangential force)
  + `fix brownian ... rng none` (explicit overdamped Euler, drag 1/M) + `fix deform xy erate
  remap x`, dt = 500 (the issue's reference set-up); granular needs ghost velocities;
- ``spg``: `pair_style spg power 1.5` + `fix spg/overdamped shear yes` + `fix deform ... remap
  v`, dt = 0.5 x the Lanczos estimate of the stability limit (what lammps_inputs/in.shear
  does), ghost velocities off;
- ``spg-ehd``: the same with EHD near-field drag (`ehd yes`, ghost velocities on);
- ``spg x2 newton off``: two ranks without the reverse communication of ghost forces;
- ``spg-lammps-check``: ``spg`` with `neigh lammps` (LAMMPS's own rebuild check), to show what
  the affine rebuild check of the fix saves;
- ``stock-best`` and ``spg-rate``: both routes at eta_s gdot / E* = 2e-7, stock at its best
  stable time step (0.95 x the converged limit 2 / lambda_max(M H)), spg at its automatic one:
  wall seconds per strain unit, what a user pays; ``spg-rate-0.8`` at 0.8 x the estimate.

The per-step set-ups shear by the same strain per step (default 1e-4) and use the same
neighbor settings (skin 0.3, bin, check every step). Printed per configuration: particle-steps
per second (N steps / loop time; median, min, max), ns per half-list neighbour pair (Pair time
/ (steps x half-list pairs per rank)), LAMMPS's time split (median over rounds, % of loop),
neighbor-list builds, the time step, wall seconds per strain unit at the configuration's
rate, the ratios to the stock route and the two-rank parallel efficiency
(rate on 2 ranks / (2 x rate on 1 rank), medians of the same invocation). Before the runs, the
pressure tensor of the first step is compared between pair spg and pair granular (they must
agree to 1e-10), and the converged stability limit is computed with 400 Lanczos iterations.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from analysis.lammps_plugin import open_lammps
from analysis.provenance import cpu_model

PHI = 0.80
CV = 0.2
MOBILITY = 0.01 / (6.0 * np.pi)  # f_phi / (6 pi R eta_s), R = 1
GAMMA = 1.0 / MOBILITY
K_HERTZ = 4.0 / 3.0
RATE_USER = 2e-7  # eta_s gdot / E* of the per-strain comparison
PER_STRAIN = ("stock-best", "spg-rate", "spg-rate-0.8")
BIN = Path(sys.executable).parent

COMMON = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
newton {newton}
comm_modify vel {vel}
read_data {data}
change_box all triclinic
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
thermo_modify norm no
thermo 0
"""
SPG = """
pair_style spg power 1.5 {near}
pair_coeff * *
fix probe all spg/overdamped safety 1.0
run 0 post no
timestep $({frac}*f_probe)
unfix probe
fix shear all deform 1 xy erate {erate} remap v
fix flow all spg/overdamped shear yes {opts}
"""
STOCK = f"""
pair_style granular
pair_coeff * * hertz {K_HERTZ!r} 0.0 damping velocity tangential linear_nohistory 0.0 0.0
timestep {{dt}}
fix shear all deform 1 xy erate {{erate}} remap x
fix flow all brownian 1.0 12345 gamma_t {GAMMA!r} rng none
"""
TAIL = """
compute pv all pressure NULL virial
run {warm}
run {steps}
print "BENCH dt $(dt:%.12g) sxy $(-c_pv[4]:%.10g)"
"""


def configurations(strain: float, dt_stock: float, dt_best: float) -> dict[str, dict]:
    """name -> (input set-up, ranks, strain per step or rate) of every benchmarked run."""
    per_step = f"$({strain!r}/dt)"

    def spg(near: str = "", erate: str | float = per_step, opts: str = "", frac: float = 0.5):
        return SPG.format(near=near, erate=erate, opts=opts, frac=frac)

    def stock(dt: float, erate: str | float = per_step):
        return STOCK.format(dt=dt, erate=erate)

    return {
        "stock": dict(setup=stock(dt_stock), vel="yes", ranks=1),
        "spg": dict(setup=spg(), vel="no", ranks=1),
        "spg-ehd": dict(setup=spg(near="ehd yes"), vel="yes", ranks=1),
        "spg-lammps-check": dict(setup=spg(opts="neigh lammps"), vel="no", ranks=1),
        "stock x2": dict(setup=stock(dt_stock), vel="yes", ranks=2),
        "spg x2": dict(setup=spg(), vel="no", ranks=2),
        "spg x2 newton off": dict(setup=spg(), vel="no", ranks=2, newton="off"),
        "stock-best": dict(setup=stock(dt_best, RATE_USER), vel="yes", ranks=1),
        "spg-rate": dict(setup=spg(erate=RATE_USER), vel="no", ranks=1),
        "spg-rate-0.8": dict(setup=spg(erate=RATE_USER, frac=0.8), vel="no", ranks=1),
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
    lmp = open_lammps(["-screen", "none", "-log", "none"])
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


def first_step_checks(data: Path) -> tuple[float, float, float]:
    """Pressure tensors of pair spg and granular on the first step, and the stability limit.

    Returns the largest difference of the two virial pressure tensors relative to their
    largest component, the converged limit 2 / (M lambda_max) (400 Lanczos iterations) and
    the automatic estimate of the same limit (default 40 iterations).
    """
    press, limits = {}, []
    for style in ("spg", "granular"):
        lmp = open_lammps(["-screen", "none", "-log", "none"])
        try:
            lmp.commands_string(COMMON.format(vel="yes", data=data, newton="on"))
            if style == "spg":
                lmp.commands_string("pair_style spg power 1.5\npair_coeff * *")
            else:
                lmp.commands_string(f"pair_style granular\npair_coeff * * hertz {K_HERTZ!r} 0.0 "
                                    "damping velocity tangential linear_nohistory 0.0 0.0")
            lmp.commands_string("compute press all pressure NULL virial\n"
                                "thermo_style custom step c_press[*]\nrun 0 post no")
            press[style] = np.array(lmp.numpy.extract_compute("press", 0, 1), dtype=float)
            if style == "spg":
                for opts in ("iterations 400", ""):
                    lmp.command(f"fix probe all spg/overdamped safety 1.0 {opts}")
                    lmp.command("run 0 post no")
                    limits.append(float(lmp.extract_fix("probe", 0, 0)))
                    lmp.command("unfix probe")
        finally:
            lmp.close()
    diff = float(np.abs(press["spg"] - press["granular"]).max() / np.abs(press["spg"]).max())
    return diff, limits[0], limits[1]


def parse_log(text: str) -> dict:
    """Loop time, time split, neighbor statistics and the BENCH line of the timed run."""
    last = text[text.rindex("Loop time of"):]
    out: dict = {"loop": float(re.search(r"Loop time of ([\d.eE+-]+)", last).group(1))}
    out["cpu"] = float(re.search(r"^([\d.]+)% CPU use", last, re.MULTILINE).group(1)) / 100.0
    split, seconds = {}, {}
    for name in ("Pair", "Neigh", "Comm", "Modify", "Output", "Other"):
        m = re.search(rf"^{name}\s*\|(.*)$", last, re.MULTILINE)
        if m:
            cols = [c.strip() for c in m.group(1).split("|")]
            seconds[name] = float(cols[1]) if len(cols) > 2 else float(cols[0])
            split[name] = float(cols[-1])
    out["split"], out["seconds"] = split, seconds
    out["neighbors"] = int(re.search(r"Total # of neighbors = (\d+)", last).group(1))
    out["builds"] = int(re.search(r"Neighbor list builds = (\d+)", last).group(1))
    m = re.search(r"^BENCH dt ([\d.eE+-]+) sxy ([\d.eE+-]+|nan|inf)", last, re.MULTILINE)
    out["dt"], out["pe"] = float(m.group(1)), float(m.group(2))
    return out


def run_config(folder: Path, name: str, cfg: dict, data: Path, warm: int, steps: int) -> dict:
    """One fresh LAMMPS run of a configuration; its parsed log."""
    tag = name.replace(" ", "_")
    script = folder / f"in.{tag}"
    script.write_text(COMMON.format(vel=cfg["vel"], data=data, newton=cfg.get("newton", "on"))
                      + cfg["setup"]
                      + TAIL.format(warm=warm, steps=steps))
    log = folder / f"log.{tag}"
    cmd = [str(BIN / "lmp"), "-in", str(script), "-log", str(log), "-screen", "none"]
    if cfg["ranks"] > 1:
        cmd = [str(BIN / "mpirun"), "-np", str(cfg["ranks"]), *cmd]
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
               OMP_NUM_THREADS="1")
    subprocess.run(cmd, check=True, env=env, capture_output=True, timeout=3600)
    return parse_log(log.read_text())



def load() -> str:
    """The system load averages, to judge the spread of the timings."""
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def summarise(name: str, cfg: dict, runs: list[dict], n: int, steps: int, strain: float) -> dict:
    """Medians over the rounds of one configuration."""
    rates = [n * steps / r["loop"] for r in runs]
    # serial runs: the same per CPU second of the process (time slices taken by other
    # processes removed); MPI ranks poll while they wait, so this means nothing there
    cpu_rates = [n * steps / (r["loop"] * min(r["cpu"], 1.0)) for r in runs]
    med = statistics.median
    ranks = cfg["ranks"]
    pair_ns = [r["seconds"]["Pair"] * 1e9 / (steps * r["neighbors"] / ranks) for r in runs]
    dt = runs[-1]["dt"]
    rate = RATE_USER if name in PER_STRAIN else strain / dt
    wall_strain = [r["loop"] / steps / (rate * dt) for r in runs]
    return {
        "rate": med(rates), "min": min(rates), "max": max(rates), "pair_ns": med(pair_ns),
        "pair_ns_best": min(pair_ns), "cpu_rate": med(cpu_rates),
        "cpu_use": med([r["cpu"] for r in runs]),
        "split": {k: med([r["split"].get(k, 0.0) for r in runs]) for k in runs[0]["split"]},
        "builds": runs[-1]["builds"], "dt": dt, "gdot": rate, "wall_strain": med(wall_strain),
        "nbr_atom": runs[-1]["neighbors"] / n, "pe": runs[-1]["pe"], "ranks": ranks,
    }


def main() -> None:
    """Build the packing, run the interleaved rounds, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--warm", type=int, default=50)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--strain", type=float, default=1e-4, help="strain per step")
    parser.add_argument("--dt-stock", type=float, default=500.0)
    parser.add_argument("--only", nargs="*", help="run only these configurations")
    args = parser.parse_args()

    print(f"SPG plugin benchmark: N = {args.n}, phi = {PHI}, radii uniform std/mean = {CV}, "
          f"Hertz, M = 0.01/(6 pi); {args.steps} timed steps (after {args.warm}) x {args.reps} "
          "interleaved rounds, a fresh lmp process per run")
    print(f"date {time.strftime('%Y-%m-%d %H:%M')}; machine: {cpu_model()}, {os.cpu_count()} "
          f"cores; python {platform.python_version()}")
    print("neighbor 0.3 bin, neigh_modify delay 0 every 1 check yes in every set-up")
    print(f"load average at start (1, 5, 15 min): {load()}")
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        data = relax(write_packing(folder / "random.data", args.n, args.seed),
                     folder / "packing.data")
        diff, limit, estimate = first_step_checks(data)
        status = "OK" if diff < 1e-10 else "FAILED"
        print(f"first-step virial pressure tensor, pair spg vs pair granular: max |dP| / max |P| "
              f"= {diff:.2e} ({status}, must be < 1e-10)")
        print(f"explicit-Euler stability limit 2/lambda_max(M H) (400 Lanczos iterations): "
              f"{limit:.5g}; automatic estimate (40 iterations): {estimate:.5g} "
              f"({estimate / limit:.4f} of it); spg time step 0.5 x estimate = "
              f"{0.5 * estimate / limit:.3f} of the limit")
        dt_best = 0.95 * limit
        configs = configurations(args.strain, args.dt_stock, dt_best)
        if args.only:
            configs = {k: v for k, v in configs.items() if k in args.only}
        runs: dict[str, list[dict]] = {name: [] for name in configs}
        for _ in range(args.reps):
            for name, cfg in configs.items():
                runs[name].append(run_config(folder, name, cfg, data, args.warm, args.steps))
        res = {name: summarise(name, configs[name], runs[name], args.n, args.steps, args.strain)
               for name in configs}
    print(f"load average at end (1, 5, 15 min): {load()}; wall {time.time() - t0:.0f} s\n")

    print(f"per step: strain {args.strain:g} per step; per strain: eta_s gdot/E* = {RATE_USER:g} "
          f"(stock-best at dt = 0.95 x limit = {dt_best:.4g}, spg-rate at its automatic dt)")
    head = (f"{'configuration':<17}{'ranks':>5}{'Mp-steps/s':>11}{'min':>7}{'max':>7}"
            f"{'ns/pair':>8}{'nbr/at':>7}{'builds':>7}{'dt':>8}{'s/strain':>10}"
            f"{'x stock':>8}{'CPU%':>6}{'per CPU s':>10}   time split (% of loop, medians)")
    print(head)
    base = {1: res.get("stock"), 2: res.get("stock x2")}
    for name, r in res.items():
        ref = res.get("stock-best") if name in PER_STRAIN else base[r["ranks"]]
        if name in PER_STRAIN and ref is not None:
            ratio = ref["wall_strain"] / r["wall_strain"]
        else:
            ratio = r["rate"] / ref["rate"] if ref else float("nan")
        split = " ".join(f"{k} {v:.1f}" for k, v in r["split"].items() if k != "Output")
        print(f"{name:<17}{r['ranks']:>5}{r['rate'] / 1e6:>11.3f}{r['min'] / 1e6:>7.2f}"
              f"{r['max'] / 1e6:>7.2f}{r['pair_ns']:>8.1f}{r['nbr_atom']:>7.2f}{r['builds']:>7d}"
              f"{r['dt']:>8.4g}{r['wall_strain']:>10.4g}{ratio:>8.2f}{100 * r['cpu_use']:>6.0f}"
              f"{r['cpu_rate'] / 1e6:>10.3f}   {split}")
    print("\nx stock: particle-steps/s over the stock route's with the same ranks; for "
          "stock-best/spg-rate: stock-best's wall s per strain unit over this one's.\n"
          "CPU%: LAMMPS's CPU use of the timed run (median); per CPU s: Mp-steps per CPU second "
          "of the process (serial runs; time slices of other processes removed)")
    for a, b in (("spg", "stock"), ("spg-rate", "stock-best"), ("spg-rate-0.8", "stock-best")):
        if a in res and b in res:
            ratio = res[a]["cpu_rate"] / res[b]["cpu_rate"]
            if a in PER_STRAIN:
                ratio *= res[a]["dt"] / res[b]["dt"]
            print(f"{a} / {b} per CPU second: {ratio:.2f}"
                  + (" (per strain unit)" if a in PER_STRAIN else " (per step)"))
    for route, par in (("stock", "stock x2"), ("spg", "spg x2"), ("spg", "spg x2 newton off")):
        if route in res and par in res:
            eff = res[par]["rate"] / (2.0 * res[route]["rate"])
            best = res[par]["max"] / (2.0 * res[route]["max"])
            print(f"parallel efficiency {par} over {route}: {eff:.3f} from the medians, "
                  f"{best:.3f} from the best rounds")
    for name in ("spg", "stock"):
        if name in res:
            r = res[name]
            print(f"{name} pair loop: {r['pair_ns']:.1f} ns per half-list pair (median), "
                  f"{r['pair_ns_best']:.1f} (best round), {r['pair_ns'] * r['cpu_use']:.1f} "
                  "(median x CPU use)")
    if "spg" in res and "spg-ehd" in res:
        print(f"EHD near field on / elastic only, cost per step: "
              f"{res['spg']['rate'] / res['spg-ehd']['rate']:.3f}")
    noise = max((r["max"] - r["min"]) / r["rate"] for r in res.values())
    print(f"noise: largest (max - min) / median over the rounds of any configuration: {noise:.2f}")
    for name in PER_STRAIN:
        if name in res:
            print(f"{name}: shear stress sigma_xy at the end of its last run "
                  f"{res[name]['pe']:.6g} (the same order in both: stable)")


if __name__ == "__main__":
    main()
