"""Relaxation candidates for the quasi-static steps, on the same packings (issue 19, item 1).

    .venv/bin/python bench/quasistatic_relax.py [--results results/default] [--strain 0.3]
        [--output FILE]

Every candidate shears the same packing of a finished campaign from rest in affine tilt steps
of ``quasistatic.dgamma`` (1e-3), each relaxed to the campaign's net-force tolerance
(``quasistatic.ftol_rel`` 1e-4 of a mean contact force, as ``lammps_inputs/in.quasistatic``
sets it), for ``--strain`` strain units, in one process on one core. The step loop is
``analysis.jobs.run_quasistatic``'s (tilt, flip at half a box length, relax with
``relax_step.lmp``), without checkpoints; the candidates:

- ``fire-t10``: the baseline, FIRE 2.0 with LAMMPS's defaults (alpha0 0.25, delaystep 20,
  tmax 10), its first time step 0.3 of the stiffest mode's inertial time: the default up to
  7f876cb;
- ``fire``: today's default (``relax_setup.lmp``), the same with ``tmax 5``: its largest
  step 1.5 of that time, below the 2 at which the integrator goes unstable on that mode;
- ``fire-t3``, ``fire-t7``: the largest step 0.9 and 2.1 of that time;
- ``fire-d5``: ``min_modify delaystep 5`` (the step grows after 5 downhill moves, not 20);
- ``fire-abc``, ``fire-t10-abc``: ``min_modify abcfire yes`` (ABC-FIRE, the bias-corrected
  velocity mixing), with tmax 5 and 10;
- ``fire-t10-a0.1``: the baseline with ``min_modify alpha0 0.1`` (less mixing at a restart);
- ``fire+pred``: a non-affine predictor: each step starts from the affine map plus the last
  elastic step's non-affine displacement (elastic: the stress rose), kept only where it lowers
  the net force of the start;
- ``fire+jacobi``: FIRE with every atom's mass set to its contact stiffness,
  2 n sum_j f_ij / h_ij (floored at 0.1 of the median), re-set before each step, and a fixed
  first time step 0.3: a Jacobi-preconditioned FIRE;
- ``cg``: conjugate gradients (``quasistatic.relax: cg``); a run whose relaxation stalls
  above the tolerance is reported as failed.

A step is *elastic* when sigma_xy rose over it and *plastic* otherwise (a stress drop); the
two trajectories part at the first plastic event, so the plastic columns compare the cost of
statistically alike events, not the same ones. Per packing and candidate: FIRE/CG iterations
in total and over the elastic and plastic steps (sum, median per step), the wall seconds of
the loop, the iterations per second, the mean sigma_xy over the second half and the number of
stress drops; then the ratio of each candidate's total iterations and seconds to the
baseline's.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.geometry import minimum_image  # noqa: E402
from analysis.jobs import Session  # noqa: E402
from analysis.provenance import cpu_model  # noqa: E402

INPUTS = ROOT / "lammps_inputs"
#: (law, phi, seed): the most expensive points of the default (n = 5, 3, piecewise, Hertz at
#: phi = 0.70) and the cheapest one (Hertz at 0.85)
PACKINGS = [("power5", "0.7", 1), ("piecewise", "0.7", 1), ("power3", "0.7", 1),
            ("power1.5", "0.7", 1), ("power1.5", "0.85", 1)]
CANDIDATES = ["fire-t10", "fire", "fire-abc", "fire-t10-abc", "fire-t10-a0.1", "fire-t3",
              "fire-t7", "fire-d5", "fire+pred", "fire+jacobi", "cg"]
#: the candidate the others are measured against: FIRE with LAMMPS's tmax, the default to 7f876cb
BASELINE = "fire-t10"
#: the FIRE options of the candidates' names (``fire-<option>``), applied after relax_setup.lmp
MIN_MODIFY = {"a0.1": "min_modify alpha0 0.1", "abc": "min_modify abcfire yes",
              "d5": "min_modify delaystep 5", "t3": "min_modify tmax 3",
              "t7": "min_modify tmax 7", "t10": "min_modify tmax 10"}


def law_args(law: str) -> str:
    return f"power {law[5:]}" if law.startswith("power") else law


def positions(session: Session) -> np.ndarray:
    n = int(session.lmp.get_natoms())
    return np.ctypeslib.as_array(session.lmp.gather_atoms("x", 1, 3)).reshape(n, 3).copy()


def set_per_atom(session: Session, name: str, values: np.ndarray, count: int) -> None:
    data = np.ascontiguousarray(values, dtype=float).ravel()
    session.lmp.scatter_atoms(name, 1, count, np.ctypeslib.as_ctypes(data))


def shortest(session: Session, d: np.ndarray) -> np.ndarray:
    """Displacements reduced to their shortest images in the current box."""
    box = [session.value(k) for k in ("lx", "ly", "lz", "xy", "xz", "yz")]
    return minimum_image(d, box)


def predictor() -> tuple[Callable, Callable]:
    """Before/after hooks of the non-affine predictor."""
    state: dict[str, np.ndarray | None] = {"step": None, "affine": None}

    def before(session: Session) -> None:
        state["affine"] = affine = positions(session)
        if state["step"] is None:
            return
        session("run 0 post no")
        f_affine = session.value("fnorm")
        set_per_atom(session, "x", affine + state["step"], 3)
        session("run 0 post no")
        if not session.value("fnorm") < f_affine:
            set_per_atom(session, "x", affine, 3)

    def after(session: Session, elastic: bool) -> None:
        step = shortest(session, positions(session) - state["affine"])
        state["step"] = step if elastic else None

    return before, after


def jacobi(exponent: float) -> tuple[Callable, Callable]:
    """Before/after hooks of the stiffness masses (Jacobi-preconditioned FIRE)."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    def before(session: Session) -> None:
        session("run 0 post no")
        lmp = session.lmp
        n = int(lmp.get_natoms())
        pl = np.array(lmp.numpy.extract_compute("qs_pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY),
                      ndmin=2)
        pp = np.array(lmp.numpy.extract_compute("qs_pp", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY),
                      ndmin=2)
        radius = np.ctypeslib.as_array(lmp.gather_atoms("radius", 1, 1)).copy()
        i, j = pp[:, 0].astype(int) - 1, pp[:, 1].astype(int) - 1
        h, f = radius[i] + radius[j] - pl[:, 0], np.abs(pl[:, 1])
        touch = (h > 0) & (f > 0)
        k = np.zeros(n)
        kij = 2.0 * exponent * f[touch] / h[touch]
        np.add.at(k, i[touch], kij)
        np.add.at(k, j[touch], kij)
        set_per_atom(session, "rmass", np.maximum(k, 0.1 * np.median(k[k > 0])), 1)
        session("timestep 0.3")

    return before, lambda session, elastic: None


def run(data: Path, law: str, candidate: str, config: dict, strain: float,
        workdir: Path) -> dict:
    qs = config["quasistatic"]
    relax = "cg" if candidate == "cg" else "fire"
    session = Session([["data_in", str(data)], ["law", law_args(law)], ["inputs", str(INPUTS)],
                       ["dgamma", repr(float(qs["dgamma"]))], ["relax", relax],
                       ["ftol_rel", repr(float(qs["ftol_rel"]))], ["outdir", str(workdir)],
                       ["resume", "0"], ["restart_file", "none"]])
    session.file(str(INPUTS / "in.quasistatic"))
    session(f"include {INPUTS / 'relax_setup.lmp'}")
    base, *hooks_named = candidate.split("+")
    for option in base.split("-")[1:]:
        session(MIN_MODIFY[option])
    hooks = []
    if "pred" in hooks_named:
        hooks.append(predictor())
    if "jacobi" in hooks_named:
        session("compute qs_pl all pair/local dist force")
        session("compute qs_pp all property/local patom1 patom2")
        hooks.append(jacobi(float(law[5:]) if law.startswith("power") else 2.0))

    def before(session: Session) -> None:
        for hook, _ in hooks:
            hook(session)

    def after(session: Session, elastic: bool) -> None:
        for _, hook in hooks:
            hook(session, elastic)
    relax_step = f"include {INPUTS / 'relax_step.lmp'}"
    session(relax_step)
    sigma, iterations = [session.value("v_sigma_xy")], []
    failed = ""
    t0 = time.perf_counter()
    for k in range(1, math.ceil(strain / float(qs["dgamma"]) - 1e-9) + 1):
        session("change_box all xy delta $(v_dgamma*ly) remap")
        if session.value("xy") > 0.5 * session.value("lx"):
            session("change_box all xy final $(xy-lx)")
        before(session)
        session("reset_timestep 0")
        session(relax_step)
        iterations.append(session.step)
        sigma.append(session.value("v_sigma_xy"))
        if not session.value("fnorm") <= session.value("v_ftol_now") * (1 + 1e-9):
            failed = f"step {k}: relaxation stopped at {session.value('fnorm'):.2e}"
            break
        after(session, sigma[-1] > sigma[-2])
    seconds = time.perf_counter() - t0
    session.lmp.close()
    it, s = np.asarray(iterations), np.asarray(sigma)
    elastic = np.diff(s)[: it.size] > 0
    half = s[s.size // 2:]
    return {"iterations": int(it.sum()), "el_sum": int(it[elastic].sum()),
            "el_med": float(np.median(it[elastic])) if elastic.any() else math.nan,
            "pl_sum": int(it[~elastic].sum()),
            "pl_med": float(np.median(it[~elastic])) if (~elastic).any() else math.nan,
            "steps": int(it.size), "drops": int((~elastic).sum()), "seconds": seconds,
            "sigma": float(half.mean()), "failed": failed}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=ROOT / "results" / "default")
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml")
    parser.add_argument("--strain", type=float, default=0.3)
    parser.add_argument("--candidates", nargs="+", default=CANDIDATES, choices=CANDIDATES)
    parser.add_argument("--output", type=Path, default=None)
    args = parser.parse_args(argv)
    out = open(args.output, "w") if args.output else sys.stdout
    config = yaml.safe_load(args.config.read_text())

    def say(line: str = "") -> None:
        print(line, file=out, flush=True)

    cpu = cpu_model()
    say("# quasi-static relaxation candidates (bench/quasistatic_relax.py)")
    say(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {cpu}, {os.cpu_count()} "
        f"cores, one process; load average {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    say(f"# from rest to strain {args.strain:g} in steps of {config['quasistatic']['dgamma']:g},"
        f" net-force tolerance {config['quasistatic']['ftol_rel']:g} of a mean contact force;"
        f" N = {config['n_particles']}")
    say("# el/pl: elastic steps (sigma_xy rose) / plastic (it fell): iteration sum, median")
    say(f"{'law':>9} {'phi':>5} {'seed':>4} {'candidate':>12} {'iter':>9} {'el sum':>9} "
        f"{'el med':>7} {'pl sum':>9} {'pl med':>7} {'drops':>5} {'s':>7} {'it/s':>7} "
        f"{'sigma_xy':>10} {'x iter':>6} {'x s':>5}")
    totals: dict[str, list[float]] = {c: [0.0, 0.0] for c in args.candidates}
    complete = set(args.candidates)
    for law, phi, seed in PACKINGS:
        data = args.results / f"packings/law~{law}/seed~{seed}/phi~{phi}/packing.data"
        base = None
        for candidate in args.candidates:
            with tempfile.TemporaryDirectory() as workdir:
                r = run(data, law, candidate, config, args.strain, Path(workdir))
            if candidate == BASELINE:
                base = r
            ratio_it = base["iterations"] / r["iterations"] if base else math.nan
            ratio_s = base["seconds"] / r["seconds"] if base else math.nan
            if r["failed"]:
                complete.discard(candidate)
            totals[candidate][0] += r["iterations"]
            totals[candidate][1] += r["seconds"]
            say(f"{law:>9} {float(phi):5.2f} {seed:4d} {candidate:>12} {r['iterations']:9d} "
                f"{r['el_sum']:9d} {r['el_med']:7.0f} {r['pl_sum']:9d} {r['pl_med']:7.0f} "
                f"{r['drops']:5d} {r['seconds']:7.1f} {r['iterations'] / r['seconds']:7.0f} "
                f"{r['sigma']:10.3e} {ratio_it:6.2f} {ratio_s:5.2f}"
                + (f"  FAILED {r['failed']}" if r["failed"] else ""))
    say()
    say(f"## totals over the packings: iterations, seconds, and {BASELINE} over each")
    fire_it, fire_s = totals.get(BASELINE, [math.nan, math.nan])
    for candidate, (it, s) in totals.items():
        note = "" if candidate in complete else " (a run failed: partial)"
        say(f"{candidate:>12}: {it:11.0f} iterations, {s:7.1f} s; {BASELINE} / this: "
            f"{fire_it / it:5.2f} (iterations), {fire_s / s:5.2f} (seconds){note}")
    # another job beside this one inflates the seconds, never the iterations
    say(f"# load average at the end {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
