"""Linear-response moduli (compute spg/elastic) against the campaign's quasi-static protocols.

    .venv/bin/python bench/modulus_protocols.py [--results results/default]
        [--config config/config.yaml] [--tolerance 0.02] [--output FILE]

For every packing of a finished campaign (default: the default campaign, 4 laws x 4 phi x
2 seeds, N = 200), the packing is read as ``lammps_inputs/in.statics`` reads it (the same
pair style, neighbour settings and force tolerance ``ftol = ftol_rel (P pi + 1e-300)
sqrt(N)``) and relaxed once more with ``lammps_inputs/relax.lmp``, as the statics do before
their protocols: the reference state of the protocols. Its energy is checked against the
protocol's reference energy (the two must be the same state), and ``compute spg/elastic``
(:func:`analysis.elastic.elastic_constants`, rattlers ``statics.rattler_contacts``) gives
its relaxed constants. Compared per packing and mode:

- the relaxed stretch moduli G_k (k = x, y, z: the volume-preserving uniaxial stretch of
  :mod:`analysis.statics`) against the protocol's G_x, G_y, G_z: the even part of the
  energy, 2 dU / (3 delta^2 V) fitted over delta = 1, 2, 3 x ``statics.ddelta`` (1e-6)
  before any plastic event, as ``analysis.campaign.statics_record`` makes them;
- the simple-shear modulus C_66 (tilt xy) against the protocol's G_shear: the slope of the
  straight line through sigma_xy at gamma = 0, 1, 2, 3 x ``statics.dgamma`` (1e-6)
  (:func:`analysis.statics.modulus_from_shear`).

Plastic events. A stretch axis rearranged when the protocol's own rule flags it
(:func:`analysis.statics.modulus_from_stretch`: dU falls, is not positive, or dU / delta^2
moves more than 10% away from its value at the smallest delta, either way: a contact that
opens or closes) or leaves no elastic point (G NaN). The shear gets the same rule on its
stress increments: walking gamma = 1, 2, 3 x dgamma, an event is a stress increment
d sigma_xy <= 0 (a drop, or no rise) or an incremental modulus d sigma_xy / d gamma more
than 10% away from the first step's. Both rules let through a smooth change of up to 10%
over the three steps, more than the 2% of the acceptance; so each mode is also classed
*linear* when every step's secant modulus
(stretch: dU / delta^2; shear: the increment) is within the tolerance of the first step's:
only then does the 3-step fit measure the linear response to the tolerance.

Acceptance (a PASS/FAIL line): on every packing/mode whose protocol saw no plastic event,
|G_LR / G_protocol - 1| <= tolerance (2%). Printed next to it: the same over the linear
modes, and against the protocol's first step alone.

Where the linear response is, independently of the protocols' strain: every mode is
repeated on the reference at a strain 10x below the protocols' (``--small-strain``,
default ddelta / 10, both signs, relaxed with relax.lmp at the campaign's tolerance; the
modulus from the even part of the energy, stretch 2 dU / (3 delta^2 V), shear
2 dU / (gamma^2 V)). A mode still beyond the tolerance there is measured once more from the
reference relaxed to a 100x tighter net force (``--tight-ftol-rel``, default
``statics.ftol_rel`` / 100) at that strain and 10x below, against the linear
response of that tighter reference, with the rattlers held fixed (the campaign's setting)
and free (``rattlers 0``: only atoms without contacts held, as the protocols hold none).

Also per packing: the lowest Hessian eigenvalue lambda_min (translations and rattlers left
out) and whether the packing is mechanically stable (lambda_min above the eigen-solver's
tolerance), and the same with the rattlers free; and per (law, phi), seed means of the
isotropic G_iso (Voigt average of the relaxed stress-strain coefficients) against the
protocols' G (median over the axes, as in statics.csv) and G_shear, and against the linear
response's own median stretch modulus and C_66.

The campaign's statics.csv (tables/), where present, is checked to hold the same protocol
values as recomputed here from the protocol files.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.campaign import even_part  # noqa: E402
from analysis.elastic import ElasticConstants, elastic_constants  # noqa: E402
from analysis.errors import TooFewPointsError  # noqa: E402
from analysis.grid import path_number  # noqa: E402
from analysis.io import read_statics_protocol  # noqa: E402
from analysis.lammps_plugin import open_lammps  # noqa: E402
from analysis.provenance import cpu_model  # noqa: E402
from analysis.statics import (  # noqa: E402
    PLASTIC_TOLERANCE,
    combine_axes,
    modulus_from_shear,
    modulus_from_stretch,
)

INPUTS = ROOT / "lammps_inputs"
AXES = ("x", "y", "z")
MODES = ("G_x", "G_y", "G_z", "G_shear")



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


class Reference:
    """One packing in LAMMPS, relaxed as in.statics relaxes the reference of its protocols.

    Parameters
    ----------
    data
        LAMMPS data file of the packing.
    law
        Law name of the campaign (``power1.5``, ``piecewise``, ...).
    ftol_rel
        Net-force tolerance relative to the mean contact force (``statics.ftol_rel``).
    workdir
        Folder for the reference dump that every deformation starts from.

    Attributes
    ----------
    energy, fnorm, volume
        Elastic energy (E* R^3), net force (E* R^2) and volume (R^3) of the reference.
    """

    def __init__(self, data: Path, law: str, ftol_rel: float, workdir: Path) -> None:
        self.lmp = open_lammps()
        self.dump = workdir / "reference.dump"
        for command in (
            "units lj", "atom_style sphere", "boundary p p p", "atom_modify map array",
            f"read_data {data}", f"pair_style spg {law_args(law)}", "pair_coeff * *",
            "neighbor 0.3 bin", "neigh_modify delay 0 every 1 check yes",
            "thermo_modify norm no", "thermo 0",
            f"variable inputs string {INPUTS}",
        ):
            self.lmp.command(command)
        self.relax(ftol_rel)

    def relax(self, ftol_rel: float) -> None:
        """Relax with relax.lmp to ``ftol_rel`` and make this the reference."""
        self.lmp.command(f"variable ftol equal {ftol_rel!r}*(press*PI+1e-300)*sqrt(atoms)")
        self.lmp.command(f"include {INPUTS}/relax.lmp")
        self.energy = self.lmp.get_thermo("pe")
        self.fnorm = self.lmp.get_thermo("fnorm")
        self.volume = self.lmp.get_thermo("vol")
        self.lmp.command("reset_timestep 0")
        self.lmp.command(f"write_dump all custom {self.dump} id x y z modify sort id "
                         "format float %.17g")

    def constants(self, rattlers: int) -> ElasticConstants:
        """compute spg/elastic on the reference."""
        self.lmp.command(f"read_dump {self.dump} 0 x y z box yes replace yes format native")
        return elastic_constants(self.lmp, rattlers=rattlers)

    def modulus(self, mode: str, strain: float) -> float:
        """The modulus of ``mode`` from the even part of the energy at +-``strain``.

        Each sign starts from the reference, deforms the box (with the atoms) as in.statics
        does (volume-preserving stretch of one axis; tilt xy) and relaxes with relax.lmp at
        the reference's tolerance. Stretch: 2 dU / (3 delta^2 V); shear: 2 dU / (gamma^2 V).
        """
        energies = []
        for sign in (1.0, -1.0):
            self.lmp.command(f"read_dump {self.dump} 0 x y z box yes replace yes "
                             "format native")
            self.lmp.command("reset_timestep 0")
            d = sign * strain
            if mode == "G_shear":
                self.lmp.command(f"change_box all xy delta {d * self.lmp.get_thermo('ly'):.17g}"
                                 " remap")
            else:
                axis = mode[-1]
                others = " ".join(f"{o} scale {1.0 / np.sqrt(1.0 + d):.16g}"
                                  for o in AXES if o != axis)
                self.lmp.command(f"change_box all {axis} scale {1.0 + d:.16g} {others} remap")
            self.lmp.command(f"include {INPUTS}/relax.lmp")
            energies.append(self.lmp.get_thermo("pe"))
        du = 0.5 * (energies[0] + energies[1]) - self.energy
        factor = 2.0 if mode == "G_shear" else 2.0 / 3.0
        return factor * du / (strain**2 * self.volume)

    def close(self) -> None:
        """Close the LAMMPS instance."""
        self.lmp.close()


def lr_moduli(constants: ElasticConstants) -> dict[str, float]:
    """The four compared moduli of the linear response: stretch x, y, z and C_66."""
    return dict(zip(MODES, [*constants.stretch_moduli, constants.shear_moduli[2]],
                    strict=True))


@dataclass(frozen=True)
class ProtocolMode:
    """One mode of the quasi-static protocol of one packing.

    Attributes
    ----------
    G
        The protocol's modulus (E*): the campaign's fit (NaN where no elastic point is left).
    G_first
        The secant modulus of the first step alone.
    secant
        The secant moduli of every step relative to the first's (stretch: dU / delta^2 of the
        even part; shear: the stress increments).
    plastic
        The protocol saw a plastic event (module docstring).
    linear
        Every step's secant modulus within the tolerance of the first's (and no event).
    """

    G: float
    G_first: float
    secant: np.ndarray
    plastic: bool
    linear: bool


def stretch_mode(delta: np.ndarray, energy: np.ndarray, energy0: float, volume: float,
                 tolerance: float) -> ProtocolMode:
    """The protocol's stretch modulus of one axis, as ``statics_record`` fits it.

    Parameters
    ----------
    delta, energy
        The axis's stretches (both signs) and relaxed energies (E* R^3).
    energy0
        Energy of the reference.
    volume
        Box volume (R^3).
    tolerance
        Relative departure of a step's secant modulus from the first's that still counts as
        linear.

    Returns
    -------
    ProtocolMode
    """
    d, du = even_part(delta, energy, energy0)
    secant = 2.0 * du / (3.0 * d**2 * volume)
    try:
        fit = modulus_from_stretch(np.concatenate([[0.0], d]), np.concatenate([[0.0], du]),
                                   volume, cubic=False)
        G, plastic = fit.G, fit.plastic
    except TooFewPointsError:
        G, plastic = float("nan"), True
    ratio = secant / secant[0] if secant[0] > 0 else np.full_like(secant, np.nan)
    linear = bool(not plastic and np.all(np.abs(ratio - 1.0) <= tolerance))
    return ProtocolMode(G, float(secant[0]), ratio, plastic, linear)


def shear_mode(gamma: np.ndarray, sigma: np.ndarray, sigma0: float,
               tolerance: float) -> ProtocolMode:
    """The protocol's simple-shear modulus, and whether it saw a plastic event.

    Parameters
    ----------
    gamma, sigma
        Tilt strains (k dgamma, k = 1 ...) and the relaxed sigma_xy at each (E*).
    sigma0
        sigma_xy of the reference.
    tolerance
        As in :func:`stretch_mode`.

    Returns
    -------
    ProtocolMode
        ``plastic`` by the stretch's rule applied to the stress increments: an increment
        <= 0, or an incremental modulus more than PLASTIC_TOLERANCE away from the first step's.
    """
    g = np.concatenate([[0.0], gamma])
    s = np.concatenate([[sigma0], sigma])
    fit = modulus_from_shear(g, s)
    increments = np.diff(s) / np.diff(g)
    plastic = bool(increments[0] <= 0.0
                   or np.any(increments <= 0.0)
                   or np.any(np.abs(increments / increments[0] - 1.0) > PLASTIC_TOLERANCE))
    ratio = increments / increments[0]
    linear = bool(not plastic and np.all(np.abs(ratio - 1.0) <= tolerance))
    return ProtocolMode(fit.G, float(increments[0]), ratio, plastic, linear)


def rel(a: float, b: float) -> float:
    """a / b - 1 (NaN where b is not finite or zero)."""
    return a / b - 1.0 if np.isfinite(b) and b != 0 else float("nan")


def main(argv: list[str] | None = None) -> int:
    """Measure every packing of the campaign and print the report.

    Parameters
    ----------
    argv
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 (the acceptance is reported as a PASS/FAIL line, not as the exit status).
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", type=Path, default=ROOT / "results" / "default",
                        help="results folder of a finished campaign (default results/default)")
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml",
                        help="the campaign's config (laws, phi, seeds, tolerances)")
    parser.add_argument("--tolerance", type=float, default=0.02,
                        help="acceptance: largest |G_LR / G_protocol - 1| (default 0.02)")
    parser.add_argument("--small-strain", type=float, default=None,
                        help="strain of the repeated modes (default statics.ddelta / 10)")
    parser.add_argument("--tight-ftol-rel", type=float, default=None,
                        help="net-force tolerance of the tighter reference (default "
                             "statics.ftol_rel / 100)")
    parser.add_argument("--output", type=Path, default=None,
                        help="write the report here instead of stdout")
    args = parser.parse_args(argv)
    out = open(args.output, "w") if args.output else sys.stdout

    def say(line: str = "") -> None:
        print(line, file=out, flush=True)

    config = yaml.safe_load(args.config.read_text())
    laws, phis, seeds = config["laws"], [path_number(p) for p in config["phi"]], config["seeds"]
    statics = config["statics"]
    ftol_rel = float(statics.get("ftol_rel", config["packing"]["ftol_rel"]))
    rattlers = int(statics["rattler_contacts"])
    tol = args.tolerance
    small = args.small_strain or float(statics["ddelta"]) / 10
    tight_ftol_rel = args.tight_ftol_rel or ftol_rel / 100
    start = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="modulus_protocols_")
    workdir = Path(tmp.name)

    say("# Linear-response moduli (compute spg/elastic) against the quasi-static stretch and")
    say("# shear protocols of the campaign (bench/modulus_protocols.py)")
    say(f"# machine: {cpu_model()}, {os.cpu_count()} cores (os.cpu_count), "
        f"{platform.system()} {platform.machine()}, python {platform.python_version()}; "
        f"one process; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    say(f"# results: {shown(args.results)}; config {shown(args.config)}: laws {laws}, "
        f"phi {phis}, seeds {seeds}, N = {config['n_particles']}")
    say(f"# reference: the packing relaxed once more with relax.lmp at ftol_rel = {ftol_rel:g}"
        f" (as in.statics); compute spg/elastic with rattlers {rattlers}; protocol steps "
        f"{config['statics']['ddelta']:g} (stretch), {config['statics']['dgamma']:g} (shear) "
        f"x 1..{config['statics']['nsteps']}")
    say(f"# plastic: the protocol's rule (dU or the sigma_xy increment not rising, or its "
        f"secant moving > {PLASTIC_TOLERANCE:.0%} away from the first step's; stretch: also G "
        f"NaN); linear: every step's secant within {tol:.0%} of the first's")
    say()

    rows, packings, refs = [], [], {}
    for law in laws:
        for phi in phis:
            for seed in seeds:
                data = args.results / f"packings/law~{law}/seed~{seed}/phi~{phi}/packing.data"
                proto_file = (args.results / f"statics/law~{law}/phi~{phi}/seed~{seed}"
                              / "protocol.txt")
                t0 = time.perf_counter()
                ref = Reference(data, law, ftol_rel, workdir)
                lr = ref.constants(rattlers)
                lr0 = ref.constants(0)
                t_lr = time.perf_counter() - t0
                values, values0 = lr_moduli(lr), lr_moduli(lr0)
                at_small = {mode: ref.modulus(mode, small) for mode in MODES}
                ref.close()
                seconds = time.perf_counter() - t0
                protocol = read_statics_protocol(proto_file)
                modes = {f"G_{axis}": stretch_mode(*protocol.stretch[axis], protocol.energy0,
                                                   protocol.volume, tol) for axis in AXES}
                gamma, sigma = protocol.shear
                modes["G_shear"] = shear_mode(gamma, sigma, protocol.sigma_xy0, tol)
                refs[(law, phi, seed)] = data
                packings.append({
                    "law": law, "phi": float(phi), "seed": seed,
                    "energy_rel": rel(ref.energy, protocol.energy0), "fnorm": ref.fnorm,
                    "lambda_min": lr.lambda_min, "eigen_tol": lr.eigen_tolerance,
                    "stable": lr.stable, "n_rattlers": lr.n_rattlers,
                    "lambda_min0": lr0.lambda_min, "stable0": lr0.stable,
                    "n_rattlers0": lr0.n_rattlers,
                    "G_iso0_rel": rel(lr0.G_iso, lr.G_iso),
                    "modes0_rel": max(abs(rel(values0[m], values[m])) for m in MODES),
                    "seconds_lr": t_lr, "seconds": seconds,
                    "G_iso": lr.G_iso, "LR_stretch_median": float(np.median(lr.stretch_moduli)),
                    "LR_C66": float(lr.shear_moduli[2]),
                    "G": combine_axes_G(modes), "G_shear": modes["G_shear"].G,
                    "n_plastic_axes": sum(modes[f"G_{a}"].plastic for a in AXES),
                })
                for name, mode in modes.items():
                    rows.append({
                        "law": law, "phi": float(phi), "seed": seed, "mode": name,
                        "protocol": mode.G, "first": mode.G_first, "LR": values[name],
                        "LR0": values0[name],
                        "rel": rel(values[name], mode.G),
                        "rel_first": rel(values[name], mode.G_first),
                        "secant": mode.secant, "plastic": mode.plastic, "linear": mode.linear,
                        "small": at_small[name], "rel_small": rel(values[name], at_small[name]),
                    })
    table = pd.DataFrame(rows)
    per = pd.DataFrame(packings)

    say("## Per packing and mode: protocol (the campaign's fit), its first step alone, the")
    say("## linear response (LR), LR / protocol - 1, LR / first step - 1; secant: each step's")
    say("## secant modulus / the first step's; event: P plastic, n non-linear (> tolerance),")
    say(f"## '.' linear; LR / G({small:g}) - 1: against the mode repeated at strain {small:g}")
    say(f"{'law':>9} {'phi':>5} {'seed':>4} {'mode':>7} {'protocol':>11} {'first step':>11} "
        f"{'LR':>11} {'LR/prot-1':>10} {'LR/first-1':>10} {'secant 2, 3':>15} {'event':>5} "
        f"{'LR/G(' + format(small, 'g') + ')-1':>14}")
    for r in rows:
        mark = "P" if r["plastic"] else ("." if r["linear"] else "n")
        sec = " ".join(f"{v:7.3f}" for v in r["secant"][1:])
        say(f"{r['law']:>9} {r['phi']:5.2f} {r['seed']:4d} {r['mode']:>7} {r['protocol']:11.4e} "
            f"{r['first']:11.4e} {r['LR']:11.4e} {r['rel']:+10.2%} {r['rel_first']:+10.2%} "
            f"{sec:>15} {mark:>5} {r['rel_small']:+14.3%}")
    say()

    elastic = table[~table["plastic"]]
    linear = table[table["linear"]]
    bad = elastic[~(elastic["rel"].abs() <= tol)]
    say(f"## Acceptance: |LR / protocol - 1| <= {tol:.0%} on every packing/mode without a "
        "plastic event")
    say(f"modes without a plastic event: {len(elastic)} of {len(table)} "
        f"({int(table['plastic'].sum())} plastic); |LR/protocol - 1| largest "
        f"{elastic['rel'].abs().max():.2%}, median {elastic['rel'].abs().median():.2%}; "
        f"{len(bad)} beyond {tol:.0%}")
    verdict = "PASS" if bad.empty else "FAIL"
    say(f"{verdict}: linear response within {tol:.0%} of the protocol on "
        f"{len(elastic) - len(bad)} of {len(elastic)} packing/modes without a plastic event")
    if not bad.empty:
        say(f"  beyond the tolerance (secant of steps 2, 3 relative to step 1; LR against the "
            f"first step and against G({small:g})):")
        for _, r in bad.iterrows():
            sec = ", ".join(f"{v:.3f}" for v in r["secant"][1:])
            say(f"    {r['law']:>9} phi {r['phi']:.2f} seed {r['seed']} {r['mode']:>7}: "
                f"LR/prot - 1 = {r['rel']:+7.2%}, secant [{sec}] "
                f"({'linear' if r['linear'] else 'non-linear'}), LR/first - 1 = "
                f"{r['rel_first']:+6.2%}, LR/G({small:g}) - 1 = {r['rel_small']:+.3%}")
    bad_lin = linear[~(linear["rel"].abs() <= tol)]
    say(f"{'PASS' if bad_lin.empty else 'FAIL'} over the linear modes only (every step within "
        f"{tol:.0%} of the first): {len(linear) - len(bad_lin)} of {len(linear)} within "
        f"{tol:.0%}, largest |LR/protocol - 1| {linear['rel'].abs().max():.2%}")
    first = elastic["rel_first"].abs()
    say(f"first step alone (strain {statics['ddelta']:g}), modes without a plastic event: "
        f"|LR/first - 1| largest {first.max():.2%}, median {first.median():.3%}; within {tol:.0%}: "
        f"{int((first <= tol).sum())} of {len(elastic)}")
    for mode in MODES:
        part = elastic[elastic["mode"] == mode]
        say(f"  {mode:>7}: {len(part):2d} without an event; |LR/protocol - 1| median "
            f"{part['rel'].abs().median():.2%}, largest {part['rel'].abs().max():.2%}; "
            f"|LR/first - 1| median {part['rel_first'].abs().median():.3%}, largest "
            f"{part['rel_first'].abs().max():.2%}")
    say()

    say(f"## The modes repeated at strain {small:g} (both signs, relaxed at ftol_rel "
        f"{ftol_rel:g})")
    s_all = table["rel_small"].abs()
    s_el = elastic["rel_small"].abs()
    say(f"|LR/G({small:g}) - 1|: median {s_all.median():.4%}, largest {s_all.max():.2%} over "
        f"all {len(table)} modes (plastic ones in the protocol included); largest "
        f"{s_el.max():.2%} over the {len(elastic)} without an event; within {tol:.0%}: "
        f"{int((s_all <= tol).sum())} of {len(table)}")
    beyond = table[~(table["rel_small"].abs() <= tol)]
    if not beyond.empty:
        say(f"beyond {tol:.0%} at {small:g}: measured again from the reference relaxed to "
            f"ftol_rel {tight_ftol_rel:g}; LR there with the rattlers held (r{rattlers}) "
            "and free (r0)")
        say(f"{'law':>9} {'phi':>5} {'seed':>4} {'mode':>7} {'LR r' + str(rattlers):>11} "
            f"{'LR r0':>11} {'G(' + format(small, 'g') + ')':>11} "
            f"{'G(' + format(small / 10, 'g') + ')':>11} {'r' + str(rattlers) + '/G-1':>9} "
            f"{'r0/G-1':>9} {'s':>5}")
        for key, group in beyond.groupby(["law", "phi", "seed"], sort=False):
            t0 = time.perf_counter()
            ref = Reference(refs[(key[0], path_number(key[1]), key[2])], key[0], ftol_rel, workdir)
            ref.relax(tight_ftol_rel)
            tight, tight0 = lr_moduli(ref.constants(rattlers)), lr_moduli(ref.constants(0))
            for mode in group["mode"]:
                g1, g2 = ref.modulus(mode, small), ref.modulus(mode, small / 10)
                say(f"{key[0]:>9} {key[1]:5.2f} {key[2]:4d} {mode:>7} {tight[mode]:11.4e} "
                    f"{tight0[mode]:11.4e} {g1:11.4e} {g2:11.4e} {rel(tight[mode], g2):+9.2%} "
                    f"{rel(tight0[mode], g2):+9.2%} {time.perf_counter() - t0:5.1f}")
            ref.close()
    say()

    say("## Per packing: the reference state, its stability and cost")
    say("## (E_rel: energy after the relaxation here / the protocol's reference energy - 1;")
    say("## lambda_min: lowest Hessian eigenvalue, E* R, translations and rattlers left out;")
    say("## stable: lambda_min > the eigen-solver's tolerance; r0: the same with the rattlers")
    say("## free; r0/r-1: G_iso with the rattlers free / held - 1, and the largest change of")
    say("## the four compared moduli; events: plastic stretch axes, P a plastic shear; s: LR")
    say("## (both rattler settings) and all")
    say(f"{'law':>9} {'phi':>5} {'seed':>4} {'E_rel':>9} {'lambda_min':>10} {'tol':>7} "
        f"{'stable':>6} {'ratt':>4} {'r0 lam_min':>11} {'r0 stab':>7} {'ratt':>4} "
        f"{'G_iso r0/r-1':>12} {'modes':>7} {'events':>6} {'s':>9}")
    shear_event = table[table["mode"] == "G_shear"].set_index(["law", "phi", "seed"])["plastic"]
    for _, p in per.iterrows():
        ev = "P" if shear_event[(p["law"], p["phi"], p["seed"])] else "-"
        say(f"{p['law']:>9} {p['phi']:5.2f} {p['seed']:4d} {p['energy_rel']:+9.1e} "
            f"{p['lambda_min']:10.3e} {p['eigen_tol']:7.1e} {str(p['stable']):>6} "
            f"{p['n_rattlers']:4d} {p['lambda_min0']:11.3e} {str(p['stable0']):>7} "
            f"{p['n_rattlers0']:4d} {p['G_iso0_rel']:+12.2%} {p['modes0_rel']:7.2%} "
            f"{str(p['n_plastic_axes']) + ev:>6} {p['seconds_lr']:4.2f} {p['seconds']:4.1f}")
    unstable = per[~per["stable"]]
    say(f"stable packings (rattlers held, the campaign's setting): {int(per['stable'].sum())} "
        f"of {len(per)}" + ("" if unstable.empty else "; unstable: " + ", ".join(
            f"{r['law']} phi {r['phi']:.2f} seed {r['seed']} (lambda_min {r['lambda_min']:.2e})"
            for _, r in unstable.iterrows())))
    unstable0 = per[~per["stable0"]]
    say(f"with the rattlers free: {int(per['stable0'].sum())} stable; lambda_min <= tolerance "
        "on " + (", ".join(f"{r['law']} phi {r['phi']:.2f} seed {r['seed']} "
                          f"({r['lambda_min0']:.1e}, tolerance {r['eigen_tol']:.0e})"
                          for _, r in unstable0.iterrows()) or "none"))
    hertz = per[(per["law"] == "power1.5") & np.isclose(per["phi"], 0.70) & (per["seed"] == 2)]
    for _, r in hertz.iterrows():
        say(f"Hertz phi 0.70 seed 2 (a negative eigenvalue in an earlier measurement): "
            f"lambda_min {r['lambda_min']:.3e} E* R with its {r['n_rattlers']} rattlers held, "
            f"{'stable' if r['stable'] else 'UNSTABLE'}; {r['lambda_min0']:.3e} E* R with them "
            f"free; {r['n_plastic_axes']} plastic stretch axes, shear "
            f"{'plastic' if shear_event[('power1.5', 0.70, 2)] else 'elastic'} in the protocol")
    say(f"largest |E_rel| {per['energy_rel'].abs().max():.1e}: the protocols' reference state")
    say()

    csv = args.results / "tables" / "statics.csv"
    if csv.is_file():
        stat = pd.read_csv(csv)
        merged = per.merge(stat, on=["law", "phi", "seed"], suffixes=("", "_csv"))
        worst = {c: float(np.nanmax(np.abs(merged[c] - merged[f"{c}_csv"])
                                    / np.abs(merged[f"{c}_csv"]))) for c in ("G", "G_shear")}
        mismatch = int((merged["n_plastic_axes"] != merged["n_plastic_axes_csv"]).sum())
        say(f"statics.csv: {len(merged)} of {len(per)} packings matched; the protocol's G and "
            f"G_shear recomputed here against the table: largest relative difference "
            f"{worst['G']:.1e}, {worst['G_shear']:.1e}; n_plastic_axes different on "
            f"{mismatch}")
    else:
        say(f"statics.csv: not found under {shown(args.results)}/tables (protocol values "
            "recomputed from the protocol files only)")
    say()

    say("## Per (law, phi), seed means: G_iso (linear response, isotropic Voigt average) against")
    say("## the protocols' G (median over the non-plastic axes, as statics.csv) and G_shear,")
    say("## and the linear response's own median stretch modulus and C_66")
    say(f"{'law':>9} {'phi':>5} {'G_iso':>10} {'G prot':>10} {'G_iso/G':>8} {'G_shear':>10} "
        f"{'G_iso/Gsh':>9} {'LR med str':>10} {'LR C66':>10} {'G_iso/C66':>9}")
    means = per.groupby(["law", "phi"], sort=False).mean(numeric_only=True)
    for (law, phi), m in means.iterrows():
        say(f"{law:>9} {phi:5.2f} {m['G_iso']:10.4e} {m['G']:10.4e} {m['G_iso'] / m['G']:8.3f} "
            f"{m['G_shear']:10.4e} {m['G_iso'] / m['G_shear']:9.3f} "
            f"{m['LR_stretch_median']:10.4e} {m['LR_C66']:10.4e} "
            f"{m['G_iso'] / m['LR_C66']:9.3f}")
    ratio_g = means["G_iso"] / means["G"]
    ratio_s = means["G_iso"] / means["G_shear"]
    say(f"G_iso / G (protocol stretch median): median {np.nanmedian(ratio_g):.3f}, range "
        f"{np.nanmin(ratio_g):.3f} - {np.nanmax(ratio_g):.3f}; G_iso / G_shear: median "
        f"{np.nanmedian(ratio_s):.3f}, range {np.nanmin(ratio_s):.3f} - {np.nanmax(ratio_s):.3f}")
    say()
    say(f"# wall time {time.perf_counter() - start:.1f} s (relaxation and both elastic "
        f"computations {per['seconds_lr'].sum():.1f} s for {len(per)} packings)")
    tmp.cleanup()
    if args.output:
        out.close()
    return 0


def combine_axes_G(modes: dict[str, ProtocolMode]) -> float:
    """The protocol's G of a packing: the median over the non-plastic axes (over all if each
    rearranged), as :func:`analysis.statics.combine_axes` makes it for statics.csv."""
    from analysis.statics import StretchModulus

    moduli = [StretchModulus(modes[f"G_{a}"].G, np.nan, np.nan, 0.0, 0, 0.0,
                             modes[f"G_{a}"].plastic) for a in AXES]
    return combine_axes(moduli).G


if __name__ == "__main__":
    sys.exit(main())
