"""Expected wall time of the shear and quasi-static jobs: their time limits and checkpoints.

Each estimate uses the stiffness of the job's own start configuration: the stability bound
dt_stable = 2 / (M lambda_max) of the overdamped scheme, which fix spg/overdamped estimates
(Lanczos) and the statics (for the packings) and every shear run (for its end state) record.
A shear run takes its time step from that same bound, dt = min(dt_safety dt_stable,
strain_step_max / gdot), or with the implicit integrator from the modulus, dt =
min(dt_implicit eta_s / G, strain_step_max / gdot), so its step count to strain_max is known
before it starts; a
quasi-static run's relaxations take a number of iterations per strain step that follows the
contrast between the softest and stiffest response, G dt_stable (fitted on the default
campaign). The constants are one-core seconds of the default campaign (N = 200); at larger N
the cost per particle falls, so the estimates err long (``bench/runtime_estimate.out``).

The checkpoint spacing follows: a run checkpoints (and checks its stop rule) every
``strain_restart`` / 2^k strain units, the largest spacing expected to take at most
``checkpoint_minutes`` on one core. It depends only on the config and on the recorded
bounds, not on the machine or the ranks, so the same campaign gives the same chunks anywhere.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis import grid

#: Seconds of a job outside its LAMMPS loops: Python, LAMMPS and plugin start-up, set-up,
#: output (default campaign: 0.72-1.28 s per shear run, median 0.91 s).
START_SECONDS = 1.0
#: One-core seconds per particle and time step of a shear run, without and with near-field
#: drag (default campaign, N = 200: medians 1.5e-7 and 2.0e-7; N = 10,000: 1.1e-7).
SHEAR_PARTICLE_STEP = 1.5e-7
SHEAR_PARTICLE_STEP_NEARFIELD = 2.1e-7
#: The same for the implicit integrator, whose steps also store the contact stiffness and
#: solve a linear system by CG: 3-4 Euler steps (bench/bench_integrator.out, N = 200).
SHEAR_PARTICLE_STEP_IMPLICIT = 6.0e-7
#: The same for the adaptive step (fix spg/overdamped adapt): two force evaluations and two
#: CG solves a step, retried steps and null steps included (bench/bench_lowrate.out, N = 200:
#: 0.9-1.6e-6 from 1e-5 to 1e-7, 2.1-2.2e-6 at 1e-8).
SHEAR_PARTICLE_STEP_ADAPTIVE = 1.5e-6
#: Steps per strain unit of the adaptive step at eta_s gdot / G = x: ADAPT_A x^-ADAPT_B, at
#: least 1 / strain_step_max (shear.adapt_tol 1e-3, N = 200: 1,550-1,870 at 1e-5, 4,900 at
#: 1e-6, 11,200-13,100 at 1e-7, bench/bench_lowrate.out; the plastic events, resolved in
#: time, set it at the low rates).
ADAPT_STEPS_A = 13.0
ADAPT_STEPS_B = 0.43
#: One-core seconds per particle and relaxation iteration of a quasi-static run (0.9-1.6e-7).
QS_PARTICLE_ITERATION = 1.2e-7
#: Relaxation iterations per quasi-static step: A (G dt_stable)^-B at fphi = 1 and N = 200
#: (FIRE with tmax 5, ftol_rel 1e-4, dgamma 1e-3: the least-squares fit on the logarithms of
#: the 32 default runs of bench/quasistatic_stage.out, every one within 1.7x of it), growing
#: as N^(1/3). ABC-FIRE (quasistatic.relax: abcfire) takes about 5% fewer.
QS_ITERATIONS_A = 50.5
QS_ITERATIONS_B = 0.578
QS_ITERATIONS_N_EXPONENT = 1.0 / 3.0
QS_ITERATIONS_N_REF = 200


def shear_time_step(scale: float, factor: float, strain_step_max: float,
                    rate_estar: float) -> float:
    """The time step a shear run takes (in.shear): min(factor scale, strain_step_max / gdot),
    in eta_s/E*, with the integrator's scale (f_ID) and factor (dt_safety or dt_implicit)."""
    return min(factor * scale, strain_step_max / rate_estar)


def adaptive_steps_per_strain(rate_g: float, strain_step_max: float) -> float:
    """Expected steps per strain unit of the adaptive step at eta_s gdot / G = ``rate_g``."""
    return max(1.0 / strain_step_max, ADAPT_STEPS_A * rate_g ** -ADAPT_STEPS_B)


def shear_seconds(n_particles: int, strain: float, rate_estar: float, dt: float,
                  nearfield: bool, integrator: str = "euler") -> float:
    """Expected one-core wall seconds of a shear run of ``strain`` strain units; for the
    adaptive step ``dt`` is its mean step (:func:`adaptive_steps_per_strain`)."""
    steps = math.ceil(strain / (rate_estar * dt))
    if integrator == "adaptive":
        return START_SECONDS + steps * n_particles * SHEAR_PARTICLE_STEP_ADAPTIVE
    if integrator == "implicit":
        cost = SHEAR_PARTICLE_STEP_IMPLICIT
    else:
        cost = SHEAR_PARTICLE_STEP_NEARFIELD if nearfield else SHEAR_PARTICLE_STEP
    return START_SECONDS + steps * n_particles * cost


def quasistatic_iterations(n_particles: int, modulus: float, dt_stable_fphi1: float) -> float:
    """Expected relaxation iterations per strain step of a quasi-static run."""
    contrast = max(modulus * dt_stable_fphi1, 1e-12)
    per_step = QS_ITERATIONS_A * contrast ** -QS_ITERATIONS_B
    return per_step * (n_particles / QS_ITERATIONS_N_REF) ** QS_ITERATIONS_N_EXPONENT


def quasistatic_seconds(n_particles: int, strain: float, dgamma: float, modulus: float,
                        dt_stable_fphi1: float) -> float:
    """Expected one-core wall seconds of a quasi-static run of ``strain`` strain units."""
    steps = math.ceil(strain / dgamma - 1e-9)
    iterations = steps * quasistatic_iterations(n_particles, modulus, dt_stable_fphi1)
    return START_SECONDS + iterations * n_particles * QS_PARTICLE_ITERATION


def time_limit_minutes(seconds: float, attempt: int, *, factor: float,
                       margin_minutes: float) -> int:
    """Scheduler time limit in whole minutes: margin + factor x the expected one-core minutes
    (at least 1), times the attempt. One-core, so on K ranks it errs long by about K."""
    return max(1, math.ceil(margin_minutes + factor * seconds / 60)) * attempt


def chunk_strain(strain_max: float, seconds: float, strain_restart: float,
                 checkpoint_minutes: float) -> float:
    """Strain between checkpoints: strain_restart / 2^k, the largest expected to take at most
    ``checkpoint_minutes`` on one core (``seconds``: the one-core estimate to strain_max)."""
    chunk = strain_restart
    while chunk / strain_max * seconds > 60 * checkpoint_minutes and chunk > 1e-6 * strain_max:
        chunk /= 2
    return chunk


def packing_stability(modulus_file: str | Path, seed: int) -> float:
    """The stability bound at fphi = 1 of the packing of ``seed``, as its statics recorded it
    (``modulus.json``, ``seeds[].dt_stable_fphi1``)."""
    records = json.loads(Path(modulus_file).read_text())["seeds"]
    value = next((r.get("dt_stable_fphi1") for r in records if int(r["seed"]) == seed), None)
    if value is None or not value > 0:
        raise ValueError(
            f"{modulus_file} records no stability bound dt_stable_fphi1 for seed {seed} (its "
            "statics predate it): rerun them with 'snakemake --forcerun statics'"
        )
    return float(value)


def end_stability(timeseries: str | Path) -> float:
    """Forward Euler's stability bound (at the run's fphi) in the end state of a shear run,
    whatever its integrator, from its HDF5 attribute ``dt_stable_end``."""
    import h5py  # here, not at the top: the Snakefile imports this module at every start

    with h5py.File(timeseries, "r") as handle:
        value = handle.attrs.get("dt_stable_end")
    if value is None or not value > 0:
        raise ValueError(
            f"{timeseries} records no dt_stable_end (the run predates it): rerun it with "
            "'snakemake --forcerun shear'"
        )
    return float(value)


def shear_job_time_step(config: Mapping[str, Any], rate_estar: float, seed: int,
                        modulus_file: str | Path, previous: str | Path | None = None,
                        integrator: str = "euler") -> float:
    """The time step a shear run of the campaign ``config`` will take with ``integrator``:
    euler, from the stability bound of its start state, the end state of the previous (higher)
    rate's run ``previous`` or the packing of ``seed`` (its statics in ``modulus_file``);
    implicit, from the modulus G of ``modulus_file``."""
    shear = config["shear"]
    if integrator == "adaptive":  # its mean step
        modulus = json.loads(Path(modulus_file).read_text())["G"]
        steps = adaptive_steps_per_strain(rate_estar / modulus, shear["strain_step_max"])
        return 1.0 / (steps * rate_estar)
    if integrator == "implicit":
        modulus = json.loads(Path(modulus_file).read_text())["G"]
        return lammps_time_step(shear["dt_implicit"], modulus, shear["strain_step_max"],
                                rate_estar)
    if previous is not None:
        scale = end_stability(previous)
    else:
        scale = packing_stability(modulus_file, seed) / shear["fphi"]
    return shear_time_step(scale, shear["dt_safety"], shear["strain_step_max"], rate_estar)


#: The implicit integrator is taken only where its step is at least this many times forward
#: Euler's: an implicit step costs about 3 Euler steps (bench/bench_integrator.out; 2-2.5x per
#: particle-step in the default campaign's runs), so below it the implicit one cannot win.
IMPLICIT_MIN_STEP_RATIO = 4.0


def shear_integrator(config: Mapping[str, Any], law: str, nearfield: str, rate_estar: float,
                     seed: int, modulus_file: str | Path,
                     previous: str | Path | None = None) -> str:
    """The integrator of a shear run: ``shear.law_integrator`` (else ``shear.integrator``) of
    its law, but forward Euler with a near-field drag (the implicit steps refuse it) and where
    the implicit step would not be IMPLICIT_MIN_STEP_RATIO times forward Euler's from the
    run's start state (stiff laws far from jamming, where G dt is large for Euler too). Where
    the law's choice is adaptive, the run takes whichever of the three is expected cheapest
    (the adaptive step costs more per step and wins at low rates)."""
    shear = config["shear"]
    chosen = shear["law_integrator"].get(law, shear["integrator"])
    if nearfield != "none" or chosen == "euler":
        return "euler"
    if chosen == "adaptive":
        cost = {name: shear_job_seconds(config, rate_estar, nearfield, seed, modulus_file,
                                        previous, integrator=name)
                for name in ("euler", "implicit", "adaptive")}
        return min(cost, key=cost.get)
    steps = {name: shear_job_time_step(config, rate_estar, seed, modulus_file, previous, name)
             for name in ("euler", "implicit")}
    return "implicit" if steps["implicit"] >= IMPLICIT_MIN_STEP_RATIO * steps["euler"] else "euler"


def shear_job_seconds(config: Mapping[str, Any], rate_estar: float, nearfield: str, seed: int,
                      modulus_file: str | Path, previous: str | Path | None = None,
                      integrator: str = "euler") -> float:
    """Expected one-core seconds of a shear run of the campaign to its strain_max."""
    dt = shear_job_time_step(config, rate_estar, seed, modulus_file, previous, integrator)
    return shear_seconds(config["n_particles"], config["shear"]["strain_max"], rate_estar, dt,
                         nearfield=nearfield != "none", integrator=integrator)


def quasistatic_job_seconds(config: Mapping[str, Any], seed: int,
                            modulus_file: str | Path) -> float:
    """Expected one-core seconds of a quasi-static run of the campaign to its strain_max."""
    qs = config["quasistatic"]
    modulus = json.loads(Path(modulus_file).read_text())["G"]
    return quasistatic_seconds(config["n_particles"], qs["strain_max"], qs["dgamma"], modulus,
                               packing_stability(modulus_file, seed))


# --------------------------------------------------------------------------------------------
# The plan of a run, made when its job starts (analysis/jobs.py): the files it reads (the
# statics' modulus.json, the previous rate's stress.h5) exist only then, so no input, param
# or resource function of the workflow may open them while the DAG is built
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ShearPlan:
    """How a shear run runs: its rate, integrator, time-step factor, checkpoint spacing."""

    rate_estar: float  #: applied rate eta_s gdot / E*
    modulus: float  #: G of the run's (law, phi), E*
    integrator: str  #: euler, implicit or adaptive
    dt_factor: float  #: dt_safety (euler) or dt_implicit (implicit; adaptive: its first step)
    #: the time step LAMMPS takes (eta_s / E*; :func:`lammps_time_step`): implicit, and the
    #: adaptive step's first; 0 for euler, whose step LAMMPS sets from the stability bound of
    #: the start state (dt_factor of it, at most strain_step_max / rate)
    dt: float
    adapt_tol: float  #: the adaptive step's tolerance (shear.adapt_tol; 0 for the others)
    chunk_strain: float  #: strain between checkpoints and stop-rule checks
    seconds: float  #: expected one-core seconds to strain_max


def lammps_time_step(dt_implicit: float, modulus: float, strain_step_max: float,
                     rate_estar: float) -> float:
    """The implicit step's time step, min(dt_implicit eta_s / G, strain_step_max / gdot), as
    LAMMPS takes it: from G and the rate as the launcher writes them (10 digits), the
    result rounded to 10 digits, as in.shear's ``timestep $(...:%.10g)`` did before the plan
    handed it over (the runs' trajectories, chaotic, follow the last bit of the step).
    tests/plugin/test_plan_time_step.py checks it against LAMMPS's own arithmetic."""
    modulus_10 = float(format(modulus, ".10g"))
    rate_10 = float(format(rate_estar, ".10g"))
    return float(format(min(dt_implicit / modulus_10, strain_step_max / rate_10), ".10g"))


def modulus_of(modulus_file: str | Path, needed_for: str) -> float:
    """The modulus G (E*) that the statics recorded in ``modulus_file``; ValueError unless > 0."""
    modulus = json.loads(Path(modulus_file).read_text())["G"]
    if not modulus > 0:
        raise ValueError(
            f"the modulus G in {modulus_file} is {modulus}: the linear-response modulus of the "
            f"packings is not positive, so {needed_for} cannot be set; see the statics' "
            "elastic.json (lambda_min, G_iso) of each seed"
        )
    return float(modulus)


def shear_plan(config: Mapping[str, Any], law: str, nearfield: str, rate: float,
               rate_units: str, seed: int, modulus_file: str | Path,
               previous: str | Path | None = None) -> ShearPlan:
    """The plan of one shear run of the campaign ``config`` (its ``n_particles``, ``shear``
    and ``jobs`` sections), at ``rate`` in ``rate_units`` (G: eta_s gdot / G; Estar)."""
    shear = config["shear"]
    modulus = modulus_of(modulus_file, "the run's rate and time step")
    rate_estar = grid.rate_estar(rate, modulus, rate_units)
    chosen = shear_integrator(config, law, nearfield, rate_estar, seed, modulus_file, previous)
    seconds = shear_job_seconds(config, rate_estar, nearfield, seed, modulus_file, previous,
                                integrator=chosen)
    return ShearPlan(
        rate_estar=rate_estar, modulus=modulus, integrator=chosen,
        dt_factor=shear["dt_implicit"] if chosen != "euler" else shear["dt_safety"],
        dt=0.0 if chosen == "euler" else lammps_time_step(
            shear["dt_implicit"], modulus, shear["strain_step_max"], rate_estar),
        adapt_tol=shear["adapt_tol"] if chosen == "adaptive" else 0.0,
        chunk_strain=chunk_strain(shear["strain_max"], seconds, shear["strain_restart"],
                                  config["jobs"]["checkpoint_minutes"]),
        seconds=seconds,
    )


def quasistatic_chunk_strain(config: Mapping[str, Any], seed: int,
                             modulus_file: str | Path) -> float:
    """Strain between the checkpoints of a quasi-static run of the campaign ``config``."""
    qs = config["quasistatic"]
    return chunk_strain(qs["strain_max"], quasistatic_job_seconds(config, seed, modulus_file),
                        qs["strain_restart"], config["jobs"]["checkpoint_minutes"])
