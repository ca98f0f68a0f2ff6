"""What the finite box does to the shear modulus at the default N: G_iso at N = 200 and 1000.

    .venv/bin/python bench/modulus_finite_size.py [--law power1.5] [--phi 0.70 0.75 0.80 0.85]
        [--n-small 200 --seeds-small 1 ... 8] [--n-large 1000 --seeds-large 1 ... 8]
        [--jobs 2] [--workdir DIR] [--campaign-results results/default] [--output FILE]

Packings are made the way the campaign makes them (config/config.yaml: polydispersity,
radius distribution, growth rate, dphi, ftol_rel): the hard-sphere growth of
:func:`analysis.packing.jammed_packing` (spheropack), then the compression chain through the
phi in LAMMPS, one target at a time from the packing of the previous one, each a
``python -m analysis.jobs compress`` job on ``lammps_inputs/in.compress`` with the -var values
of ``compress_params`` in workflow/rules/common.smk (the job makes the packing mechanically
stable afterwards if it is not: its pushes along an unstable mode are counted here). Each
packing is then relaxed once more with ``lammps_inputs/relax.lmp`` at the same tolerance, as
``in.statics`` relaxes its reference, and ``compute spg/elastic``
(:func:`analysis.elastic.elastic_constants`, rattlers ``statics.rattler_contacts``) gives:

- G_iso, the isotropic (Voigt) average of the relaxed stress-strain coefficients: the G of
  an isotropic medium, which a finite packing approaches as N grows;
- the anisotropy of the packing: the three stretch moduli G_x, G_y, G_z (the volume-preserving
  stretch of the campaign's stretch protocol) and the three simple-shear moduli C_44, C_55,
  C_66 (the shear protocol measures C_66), their spreads (max - min) / mean, and the mean of
  the stretch moduli over the mean of the shear moduli (1 for an isotropic medium);
- the ratio of what the two protocols of the campaign would measure in their linear limit:
  the median of the stretch moduli over C_66.

Per (N, phi): the seed mean of G_iso, its standard deviation over seeds, the standard error of
the mean, and the ratio of the small-N mean to the large-N one with its error (the two
standard errors combined). Every (N, seed) chain runs as one worker process (``--jobs`` at
once); their wall times are printed. ``--campaign-results``: the N = 200 packings of seeds
present in a finished default campaign are compared with the ones made here (the same recipe
gives the same packing).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.grid import path_number  # noqa: E402
from analysis.provenance import cpu_model  # noqa: E402

INPUTS = ROOT / "lammps_inputs"
PUSHED = re.compile(r"compress: unstable packing")



def shown(path: Path) -> str:
    """A path for the output: relative to the repository if inside it, else its last two
    parts (no absolute path of this machine in a committed output)."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return ".../" + "/".join(path.parts[-2:])


def law_args(law: str) -> str:
    """pair_style spg arguments of a law name: 'power1.5' -> 'power 1.5'."""
    return "piecewise" if law == "piecewise" else f"power {law.removeprefix('power')}"


# --------------------------------------------------------------------------------------------
# Worker: one (N, seed) chain
# --------------------------------------------------------------------------------------------


def compress(start: Path, target: str, out: Path, law: str, config: dict) -> tuple[float, int]:
    """One compression job of the campaign, from ``start`` to phi = ``target``.

    Returns
    -------
    seconds : float
        Wall time of the job.
    pushes : int
        Pushes along an unstable mode that the job needed to make the packing stable.

    Raises
    ------
    RuntimeError
        The job failed (its last output lines in the message).
    """
    variables = {
        "inputs": str(INPUTS), "data_in": str(start), "law": law_args(law), "target": target,
        "data_out": str(out), "dphi": repr(float(config["packing"]["dphi"])),
        "ftol_rel": repr(float(config["packing"]["ftol_rel"])),
    }
    command = [sys.executable, "-m", "analysis.jobs", "compress", "--input",
               str(INPUTS / "in.compress"), "--describe", f"compression to {target}",
               "--rattler-contacts", str(config["statics"]["rattler_contacts"])]
    for name, value in variables.items():
        command += ["--var", name, value]
    t0 = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0 or not out.is_file():
        tail = "\n".join((done.stdout + done.stderr).splitlines()[-10:])
        raise RuntimeError(f"compression to {target} failed:\n{tail}")
    return seconds, len(PUSHED.findall(done.stdout))


def measure(data: Path, law: str, ftol_rel: float, rattlers: int) -> dict:
    """The packing relaxed as in.statics relaxes its reference, and its elastic constants.

    Returns
    -------
    dict
        G_iso, stretch (3), shear (C_44, C_55, C_66), lambda_min, stable, n_rattlers (E*, E* R).
    """
    from analysis.elastic import elastic_constants
    from analysis.lammps_plugin import open_lammps

    lmp = open_lammps()
    try:
        for command in (
            "units lj", "atom_style sphere", "boundary p p p", "atom_modify map array",
            f"read_data {data}", f"pair_style spg {law_args(law)}", "pair_coeff * *",
            "neighbor 0.3 bin", "neigh_modify delay 0 every 1 check yes",
            "thermo_modify norm no", "thermo 0", f"variable inputs string {INPUTS}",
            f"variable ftol equal {ftol_rel!r}*(press*PI+1e-300)*sqrt(atoms)",
            f"include {INPUTS}/relax.lmp",
        ):
            lmp.command(command)
        pressure = lmp.get_thermo("press")
        c = elastic_constants(lmp, rattlers=rattlers)
    finally:
        lmp.close()
    return {"G_iso": c.G_iso, "stretch": c.stretch_moduli.tolist(),
            "shear": c.shear_moduli.tolist(), "lambda_min": c.lambda_min, "stable": c.stable,
            "n_rattlers": c.n_rattlers, "pressure": pressure}


def worker(n: int, seed: int, law: str, phis: list[str], config: dict, workdir: Path) -> dict:
    """Make the packings of one (N, seed) chain and measure each; a JSON-able record."""
    from analysis.io import write_lammps_data
    from analysis.packing import jammed_packing

    folder = workdir / f"N{n}" / f"seed{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    packing = jammed_packing(n, polydispersity=config["polydispersity"],
                             distribution=config["radius_distribution"], seed=seed,
                             growth_rate=config["packing"]["growth_rate"])
    start = folder / "ls.data"
    write_lammps_data(start, packing.positions, packing.radii, packing.box_length,
                      comment=f"Lubachevsky-Stillinger packing, seed {seed}, "
                      f"phi {packing.phi:.6f}")
    record = {"n": n, "seed": seed, "phi_ls": packing.phi,
              "box": packing.box_length, "seconds_ls": time.perf_counter() - t0, "points": []}
    for phi in sorted(phis, key=float):
        out = folder / f"phi{phi}.data"
        seconds, pushes = compress(start, phi, out, law, config)
        t1 = time.perf_counter()
        values = measure(out, law, float(config["packing"]["ftol_rel"]),
                         int(config["statics"]["rattler_contacts"]))
        record["points"].append({"phi": float(phi), "data": str(out), "pushes": pushes,
                                 "seconds_compress": seconds,
                                 "seconds_elastic": time.perf_counter() - t1, **values})
        start = out
    record["seconds"] = time.perf_counter() - t0
    return record


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def spread(values: np.ndarray, scale: float) -> float:
    """(max - min) / scale (scale: G_iso; a mean could be near zero, moduli can be negative)."""
    values = np.asarray(values, dtype=float)
    return float((values.max() - values.min()) / scale)


def seed_stats(values: list[float]) -> tuple[float, float, float]:
    """Mean, standard deviation (ddof 1) and standard error of the mean over seeds."""
    v = np.asarray(values, dtype=float)
    std = float(v.std(ddof=1)) if v.size > 1 else float("nan")
    return float(v.mean()), std, std / np.sqrt(v.size)


def run_chain(args: argparse.Namespace, n: int, seed: int) -> dict:
    """One (N, seed) chain in a worker process; its record."""
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", str(n), str(seed),
               "--law", args.law, "--phi", *args.phi, "--config", str(args.config),
               "--workdir", str(args.workdir)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"chain N = {n} seed {seed} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def campaign_check(records: list[dict], results: Path, law: str) -> list[str]:
    """Lines comparing the packings made here with a finished campaign's (same N, seed)."""
    from analysis.io import read_lammps_data

    lines = []
    for record in records:
        for point in record["points"]:
            theirs = (results / f"packings/law~{law}/seed~{record['seed']}"
                      / f"phi~{path_number(point['phi'])}/packing.data")
            if not theirs.is_file():
                continue
            a, b = read_lammps_data(point["data"]), read_lammps_data(theirs)
            if a.positions.shape != b.positions.shape:
                continue
            dx = float(np.abs(a.positions - b.positions).max())
            dbox = float(np.abs(np.subtract(a.box, b.box)).max())
            lines.append(f"  N = {record['n']} seed {record['seed']} phi {point['phi']:.2f}: "
                         f"largest |dx| {dx:.1e} R, |d box| {dbox:.1e} R")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Make and measure the packings (or, with ``--worker N SEED``, one chain) and report.

    Parameters
    ----------
    argv
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0; a failed chain raises.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--law", default="power1.5", help="law name (default power1.5)")
    parser.add_argument("--phi", nargs="+", default=["0.70", "0.75", "0.80", "0.85"],
                        help="volume fractions of the chain")
    parser.add_argument("--n-small", type=int, default=200, help="the default N (200)")
    parser.add_argument("--seeds-small", type=int, nargs="+", default=list(range(1, 9)))
    parser.add_argument("--n-large", type=int, default=1000, help="the larger N (1000)")
    parser.add_argument("--seeds-large", type=int, nargs="+", default=list(range(1, 9)))
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml",
                        help="the campaign's config (packing recipe and tolerances)")
    parser.add_argument("--jobs", type=int, default=2, help="chains run at once (default 2)")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="folder for the packings (default: a temporary one, removed)")
    parser.add_argument("--campaign-results", type=Path, default=ROOT / "results" / "default",
                        help="a finished campaign whose N = n-small packings are compared")
    parser.add_argument("--output", type=Path, default=None,
                        help="write the report here instead of stdout")
    parser.add_argument("--worker", type=int, nargs=2, metavar=("N", "SEED"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    config = yaml.safe_load(args.config.read_text())
    args.phi = [path_number(p) for p in args.phi]

    if args.worker:
        record = worker(args.worker[0], args.worker[1], args.law, args.phi, config,
                        args.workdir)
        print(json.dumps(record))
        return 0

    tmp = None
    if args.workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="modulus_finite_size_")
        args.workdir = Path(tmp.name)
    out = open(args.output, "w") if args.output else sys.stdout

    def say(line: str = "") -> None:
        print(line, file=out, flush=True)

    start = time.perf_counter()
    say("# The finite-size effect on the shear modulus at the default N: G_iso (compute")
    say("# spg/elastic, isotropic Voigt average) and the anisotropy of each packing, N = "
        f"{args.n_small} against N = {args.n_large} (bench/modulus_finite_size.py)")
    say(f"# machine: {cpu_model()}, {os.cpu_count()} cores (os.cpu_count), "
        f"{platform.system()} {platform.machine()}, python {platform.python_version()}; "
        f"{args.jobs} chains at once, load average at start "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    say(f"# law {args.law}, phi {args.phi}; N = {args.n_small} seeds {args.seeds_small}, "
        f"N = {args.n_large} seeds {args.seeds_large}")
    say(f"# recipe ({shown(args.config)}): polydispersity {config['polydispersity']}, "
        f"{config['radius_distribution']} radii, growth_rate {config['packing']['growth_rate']},"
        f" dphi {config['packing']['dphi']}, ftol_rel {config['packing']['ftol_rel']:g}; "
        "compression by python -m analysis.jobs compress (in.compress), then relax.lmp and "
        f"compute spg/elastic with rattlers {config['statics']['rattler_contacts']}")
    say()

    chains = ([(args.n_large, s) for s in args.seeds_large]
              + [(args.n_small, s) for s in args.seeds_small])
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        records = list(pool.map(lambda c: run_chain(args, *c), chains))
    wall_chains = time.perf_counter() - start

    say("## Per packing: G_iso; stretch moduli G_x, G_y, G_z and shear moduli C_44, C_55, "
        "C_66 (E*);")
    say("## spreads (max - min) / G_iso; <str>/<sh>: mean stretch / mean shear modulus; "
        "med/C66: median")
    say("## stretch modulus / C_66 (the two protocols' linear limits); lambda_min (E* R); "
        "pushes: the")
    say("## compression job's pushes along an unstable mode")
    say(f"{'N':>5} {'seed':>4} {'phi':>5} {'G_iso':>10} {'G_x':>10} {'G_y':>10} {'G_z':>10} "
        f"{'C_44':>10} {'C_55':>10} {'C_66':>10} {'str spr':>7} {'sh spr':>7} "
        f"{'<str>/<sh>':>10} {'med/C66':>7} {'lambda_min':>10} {'ratt':>4} {'push':>4}")
    rows = []
    for record in sorted(records, key=lambda r: (r["n"], r["seed"])):
        for p in record["points"]:
            st, sh = np.array(p["stretch"]), np.array(p["shear"])
            row = {"n": record["n"], "seed": record["seed"], "phi": p["phi"],
                   "G_iso": p["G_iso"], "stretch_spread": spread(st, p["G_iso"]),
                   "shear_spread": spread(sh, p["G_iso"]), "str_sh": st.mean() / sh.mean(),
                   "med_c66": float(np.median(st)) / sh[2], "stable": p["stable"],
                   "lambda_min": p["lambda_min"], "pushes": p["pushes"]}
            rows.append(row)
            say(f"{record['n']:5d} {record['seed']:4d} {p['phi']:5.2f} {p['G_iso']:10.4e} "
                + " ".join(f"{v:10.4e}" for v in (*st, *sh))
                + f" {row['stretch_spread']:7.2f} {row['shear_spread']:7.2f} "
                f"{row['str_sh']:10.3f} {row['med_c66']:7.3f} {p['lambda_min']:10.2e} "
                f"{p['n_rattlers']:4d} {p['pushes']:4d}")
    say()

    say("## Per (N, phi), over seeds: G_iso mean, standard deviation and its relative value, "
        "standard")
    say("## error of the mean; the spreads' medians over seeds, the ratios' medians [ranges]")
    say(f"{'N':>5} {'phi':>5} {'seeds':>5} {'G_iso':>10} {'std':>9} {'std/mean':>8} "
        f"{'sem':>9} {'str spread':>10} {'sh spread':>9} {'<str>/<sh>':>16} {'med/C66':>16}")
    table = {}
    for n in (args.n_small, args.n_large):
        for phi in sorted({r["phi"] for r in rows}):
            part = [r for r in rows if r["n"] == n and r["phi"] == phi]
            mean, std, sem = seed_stats([r["G_iso"] for r in part])
            table[(n, phi)] = (mean, std, sem)
            ss = [r["str_sh"] for r in part]
            mc = [r["med_c66"] for r in part]
            say(f"{n:5d} {phi:5.2f} {len(part):5d} {mean:10.4e} {std:9.2e} {std / mean:8.1%} "
                f"{sem:9.2e} {np.median([r['stretch_spread'] for r in part]):10.2f} "
                f"{np.median([r['shear_spread'] for r in part]):9.2f} "
                f"{np.median(ss):6.2f} [{min(ss):.2f}, {max(ss):.2f}]"
                f" {np.median(mc):5.2f} [{min(mc):.2f}, {max(mc):.2f}]")
    say()

    say(f"## G_iso at N = {args.n_small} against N = {args.n_large} (seed means; error: the two "
        "standard errors combined)")
    say(f"{'phi':>5} {'G(' + str(args.n_small) + ')':>11} {'G(' + str(args.n_large) + ')':>11} "
        f"{'ratio':>7} {'+-':>6} {'ratio-1':>8} {'z':>6}")
    ratios = []
    for phi in sorted({r["phi"] for r in rows}):
        (ms, _, es), (ml, _, el) = table[(args.n_small, phi)], table[(args.n_large, phi)]
        ratio = ms / ml
        err = ratio * np.sqrt((es / ms) ** 2 + (el / ml) ** 2)
        ratios.append((phi, ratio, err))
        say(f"{phi:5.2f} {ms:11.4e} {ml:11.4e} {ratio:7.3f} {err:6.3f} {ratio - 1:+8.1%} "
            f"{(ratio - 1) / err:+6.1f}")
    campaign_seeds = [s for s in config["seeds"] if s in args.seeds_small]
    if campaign_seeds and len(campaign_seeds) < len(args.seeds_small):
        parts = []
        for phi in sorted({r["phi"] for r in rows}):
            own = [r["G_iso"] for r in rows
                   if r["n"] == args.n_small and r["phi"] == phi and r["seed"] in campaign_seeds]
            parts.append(f"{np.mean(own) / table[(args.n_large, phi)][0]:.2f} (phi {phi:.2f})")
        say(f"the campaign's own seeds {campaign_seeds} at N = {args.n_small}: their mean "
            f"G_iso / the N = {args.n_large} mean = " + ", ".join(parts))
    say()

    say("## Timing (wall seconds per chain: hard-sphere growth, compressions, relax + elastic "
        "constants)")
    for n in (args.n_small, args.n_large):
        part = [r for r in records if r["n"] == n]
        ls = [r["seconds_ls"] for r in part]
        comp = [sum(p["seconds_compress"] for p in r["points"]) for r in part]
        el = [sum(p["seconds_elastic"] for p in r["points"]) for r in part]
        total = [r["seconds"] for r in part]
        say(f"N = {n:5d}: {len(part)} chains; growth {np.mean(ls):6.1f} s, compression chain "
            f"{np.mean(comp):6.1f} s, elastic {np.mean(el):5.2f} s; chain {np.mean(total):6.1f} s"
            f" (range {min(total):.1f} - {max(total):.1f})")
    pushes = sum(r["pushes"] for r in rows)
    unstable = [r for r in rows if not r["stable"]]
    say(f"pushes along an unstable mode in the compression jobs: {pushes}; packings unstable "
        f"after them: {len(unstable)} of {len(rows)}")
    check = campaign_check([r for r in records if r["n"] == args.n_small],
                           args.campaign_results, args.law)
    if check:
        say(f"the N = {args.n_small} packings against the campaign's "
            f"({shown(args.campaign_results)}):")
        for line in check:
            say(line)
    say()

    say("## Reading")
    for n in (args.n_small, args.n_large):
        part = [r for r in records if r["n"] == n]
        edges = [np.mean([r["box"] * (r["phi_ls"] / float(p)) ** (1.0 / 3.0) / 2.0
                          for r in part]) for p in (args.phi[0], args.phi[-1])]
        say(f"N = {n}: box edge {edges[0]:.1f} mean diameters at phi {float(args.phi[0]):.2f}, "
            f"{edges[1]:.1f} at {float(args.phi[-1]):.2f}")
    worst = max(ratios, key=lambda t: abs(t[1] - 1.0))
    spread_small = [table[(args.n_small, p)][1] / table[(args.n_small, p)][0]
                    for p in sorted({r["phi"] for r in rows})]
    spread_large = [table[(args.n_large, p)][1] / table[(args.n_large, p)][0]
                    for p in sorted({r["phi"] for r in rows})]
    say(f"G_iso(N = {args.n_small}) / G_iso(N = {args.n_large}): "
        + ", ".join(f"{r:.2f} +- {e:.2f} (phi {p:.2f})" for p, r, e in ratios)
        + f"; the largest departure {worst[1] - 1:+.0%} at phi {worst[0]:.2f}")
    say(f"seed spread of G_iso (std/mean): N = {args.n_small} "
        f"{min(spread_small):.0%} - {max(spread_small):.0%}, N = {args.n_large} "
        f"{min(spread_large):.0%} - {max(spread_large):.0%}")
    for n in (args.n_small, args.n_large):
        part = [r for r in rows if r["n"] == n]
        ratio = np.array([r["med_c66"] for r in part])
        dev = np.abs(ratio - 1.0)
        say(f"N = {n}: spread of the stretch moduli / G_iso median "
            f"{np.median([r['stretch_spread'] for r in part]):.2f}, of the shear moduli "
            f"{np.median([r['shear_spread'] for r in part]):.2f}; mean stretch / mean shear "
            f"median {np.median([r['str_sh'] for r in part]):.2f}; the protocols' linear "
            f"limits (median stretch / C_66) differ by a median {np.median(dev):.0%}, by more "
            f"than 25% in {int((dev > 0.25).sum())} of {len(part)} packings, by more than a "
            f"factor 2 in {int(((ratio > 2.0) | (ratio < 0.5)).sum())}")
    phis_all = sorted({r["phi"] for r in rows})
    bias = all(abs(r - 1.0) <= 2.0 * e for _, r, e in ratios)
    say(("no bias beyond 2 errors at any phi: " if bias else "a bias beyond 2 errors: ")
        + f"the N = {args.n_small} seed mean of G_iso is "
        + ("that of N = " + str(args.n_large) + " within its seed errors"
           if bias else "not that of N = " + str(args.n_large)))
    cost = (np.mean([r["seconds"] for r in records if r["n"] == args.n_small])
            / np.mean([r["seconds"] for r in records if r["n"] == args.n_large]))
    need = [2.0 * (table[(args.n_small, p)][1] / table[(args.n_small, p)][0]) ** 2
            / (table[(args.n_large, p)][1] / table[(args.n_large, p)][0]) ** 2
            for p in phis_all]
    say(f"seeds at N = {args.n_small} for the relative error of the mean of 2 seeds at N = "
        f"{args.n_large}: " + ", ".join(f"{k:.0f} (phi {p:.2f})" for k, p in
                                       zip(need, phis_all, strict=True))
        + f"; a chain at N = {args.n_small} costs {cost:.2f} of one at N = {args.n_large} "
        "here (packings and elastic constants)")
    say()
    say(f"# wall time {time.perf_counter() - start:.0f} s ({wall_chains:.0f} s for the "
        f"{len(chains)} chains)")
    if args.output:
        out.close()
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
