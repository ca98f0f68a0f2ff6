# Shared helpers: the grid of the campaign, path patterns, input functions.
import json
import shlex
import sys
from itertools import product
from pathlib import Path

from analysis import codehash, grid, runtime
from analysis.figure_names import FIGURE_NAMES
from analysis.grid import path_number
from analysis.stoprule import StopRule


def check_config(cfg):
    """Consistency checks the schema cannot express; fail before any job runs."""
    phis = {path_number(p) for p in cfg["phi"]}
    nf = cfg["nearfield"]
    if (nf["ehd_phi"] or nf["mu"]) and nf["law"] not in cfg["laws"]:
        raise ValueError(
            f"config key 'nearfield.law' = {nf['law']!r} must be one of 'laws' {cfg['laws']}"
        )
    for key in ("ehd_phi", "mu_phi"):
        extra = sorted({path_number(p) for p in nf[key]} - phis)
        if extra:
            raise ValueError(
                f"config key 'nearfield.{key}' has phi {extra} not in 'phi' {sorted(phis)}"
            )
    for section in ("shear", "quasistatic"):
        StopRule.from_config(cfg[section], section)


check_config(config)

# every LAMMPS job goes through the launcher of the Python that runs snakemake (its
# LAMMPS module finds the plugin; a bare `mpirun` in a profile is the one of its MPI)
LAUNCH = f"{sys.executable} -m analysis.launcher --progress logs/{config['campaign']}/progress.txt"

# inputs live in the repository, results in the working directory (--directory)
INPUTS = str(Path(workflow.basedir) / "lammps_inputs")

# the code that decides each LAMMPS job's result, by content: a param of its rule, so that an
# edited input script or plugin source reruns exactly the jobs that read it
# (analysis/codehash.py)
CODE_HASH = {job: codehash.job_code_hash(job, Path(workflow.basedir))
             for job in codehash.JOB_SCRIPTS}

CAMPAIGN = config["campaign"]
RESULTS = f"results/{CAMPAIGN}"
LOGS = f"logs/{CAMPAIGN}"
BENCH = f"benchmarks/{CAMPAIGN}"
SHEAR = config["shear"]
QUASISTATIC = config["quasistatic"]
# the stop rules (checked in check_config); the strain between their checks is each run's plan
SHEAR_STOP = StopRule.from_config(SHEAR, "shear")
QUASISTATIC_STOP = StopRule.from_config(QUASISTATIC, "quasistatic")
JOBS = config["jobs"]
RATE_UNITS = SHEAR["rate_units"]
PHIS = sorted(path_number(p) for p in config["phi"])
SEEDS = [str(s) for s in config["seeds"]]
LAWS = list(config["laws"])


def job_args(*args, **variables):
    """The launcher's arguments, quoted for the shell: options, then LAMMPS -var values."""
    words = [str(a) for a in args]
    for name, value in variables.items():
        values = value if isinstance(value, list) else [value]
        words += ["--var", name, *(str(v) for v in values)]
    return " ".join(shlex.quote(w) for w in words)


def describe(kind, *names):
    """Input function: the job named by its wildcards, for messages ('shear run law=... ')."""

    def text(wildcards):
        return " ".join([kind, *(f"{name}={wildcards[name]}" for name in names)])

    return text


def mpi_command(wildcards, resources):
    """The MPI launcher of a job and its rank count, from the profile; '' for one rank (a
    singleton MPI process: mpirun would add 0.15 s to every job)."""
    return f"{resources.mpi} -n {resources.tasks}" if resources.mpi and resources.tasks > 1 else ""


# on a cluster these run on the submitting host: they are short, and an aggregation
# or a plot is not worth a place in the queue
localrules:
    all,
    modulus,
    aggregate_statics,
    aggregate_quasistatic,
    aggregate_flow,
    fit_statics,
    fit_flow,
    figure,


wildcard_constraints:
    law=r"power[0-9.]+|piecewise",
    phi=r"[0-9.]+",
    seed=r"[0-9]+",
    rate=r"[0-9.e+-]+",
    nearfield=r"none|ehd|mu[0-9.e+-]+",


def law_args(law):
    """pair_style spg arguments of a law name: 'power1.5' -> 'power 1.5'."""
    return "piecewise" if law == "piecewise" else f"power {law.removeprefix('power')}"


def nearfield_args(nearfield):
    """pair_style spg keywords of a near-field model: 'ehd', 'mu0.1' or 'none'."""
    if nearfield == "none":
        return ""
    if nearfield == "ehd":
        return "ehd yes"
    return f"mu {nearfield.removeprefix('mu')}"


# ---- path patterns (Paramspace style: one folder level per grid axis)


def results_path(path):
    """A path under the campaign's results."""
    return f"{RESULTS}/{path}"


def logged(path):
    """The log (or benchmark) path mirroring a results path."""
    return path.replace(RESULTS, LOGS, 1)


def benched(path):
    return path.replace(RESULTS, BENCH, 1)


PACKING_LS = results_path(grid.PACKING_LS)
PACKING = results_path(grid.PACKING)
STATICS_DIR = results_path(grid.STATICS_DIR)
MODULUS = results_path(grid.MODULUS)
QS_DIR = results_path(grid.QS_DIR)
RUN_DIR = results_path(grid.run_dir(RATE_UNITS))
TABLES = results_path("tables")
FIGURES = results_path("figures")



def statics_points():
    return [
        dict(law=law, phi=phi, seed=seed)
        for law, phi, seed in product(LAWS, PHIS, SEEDS)
    ]


def all_quasistatic_files(name):
    return [f"{QS_DIR.format(**point)}/{name}" for point in statics_points()]


def all_tables():
    names = [
        "statics", "quasistatic", "quasistatic_mean", "flow", "flow_mean",
        "fits_statics", "fits_hb", "fits_master",
    ]
    return [f"{TABLES}/{name}.csv" for name in names]


def all_figures():
    return [
        f"{FIGURES}/{name}.{ext}" for name in FIGURE_NAMES for ext in ("png", "pdf")
    ]


# ---- input functions


def shear_start(wildcards):
    """The start configuration: the quiescent packing, or the end of the next higher rate."""
    rates = grid.curve_rates(config, wildcards.law, wildcards.nearfield)
    i = rates.index(wildcards.rate)
    if SHEAR["chain_rates"] and i > 0:
        previous = RUN_DIR.format(**{**dict(wildcards), "rate": rates[i - 1]})
        return f"{previous}/final.data"
    return PACKING.format(law=wildcards.law, seed=wildcards.seed, phi=wildcards.phi)


def shear_inputs(wildcards):
    """The start configuration, the statics (G, the packing's stiffness) and, for a chained
    rate, the previous run's series (the stiffness of its end state)."""
    start = shear_start(wildcards)
    inputs = {"start": start, "modulus": MODULUS.format(law=wildcards.law, phi=wildcards.phi)}
    if start.endswith("final.data"):
        inputs["previous"] = start.replace("final.data", "stress.h5")
    return inputs


def shear_plan_config(law):
    """The config a shear run's plan is made from (analysis/runtime.py, shear_plan): its law's
    integrator and the step factors it may take, the strains of its stop rule and checkpoints,
    N. No grid key: adding a rate or a law reruns no run; changing one of these reruns the
    runs it may change."""
    chosen = SHEAR["law_integrator"].get(law, SHEAR["integrator"])
    keys = ["strain_max", "strain_restart", "strain_step_max", "fphi", "dt_safety"]
    if chosen in ("implicit", "adaptive"):
        keys.append("dt_implicit")
    if chosen == "adaptive":
        keys.append("adapt_tol")
    return {
        "n_particles": config["n_particles"],
        "shear": {**{key: SHEAR[key] for key in keys}, "integrator": chosen,
                  "law_integrator": {}},
        "jobs": {"checkpoint_minutes": JOBS["checkpoint_minutes"]},
    }


def shear_plan_request(wildcards, input):
    """What a shear run's plan is made from when its job starts (analysis/jobs.py,
    make_plan): the statics' modulus and the previous rate's end state exist only then."""
    return {
        "config": shear_plan_config(wildcards.law),
        "law": wildcards.law,
        "nearfield": wildcards.nearfield,
        "rate": float(wildcards.rate),
        "rate_units": RATE_UNITS,
        "seed": int(wildcards.seed),
        "modulus_file": input.modulus,
        "previous": input.get("previous"),
    }


def quasistatic_plan_request(wildcards, input):
    """What a quasi-static run's checkpoint spacing is made from when its job starts."""
    return {
        "config": {
            "n_particles": config["n_particles"],
            "quasistatic": {key: QUASISTATIC[key]
                            for key in ("strain_max", "strain_restart", "dgamma")},
            "jobs": {"checkpoint_minutes": JOBS["checkpoint_minutes"]},
        },
        "seed": int(wildcards.seed),
        "modulus_file": input.modulus,
    }


def ghost_velocity(wildcards):
    """Ghost atoms carry velocities only for the near-field drag (it halves the comm cost)."""
    return "no" if wildcards.nearfield == "none" else "yes"


def statics_files(name):
    """Input function: the file ``name`` of the statics of every seed of a (law, phi)."""

    def files(wildcards):
        return [
            f"{STATICS_DIR.format(law=wildcards.law, phi=wildcards.phi, seed=seed)}/{name}"
            for seed in SEEDS
        ]

    return files


# ---- expected wall time of the long jobs: time limits and checkpoint spacing
# (analysis/runtime.py: from the stiffness of each run's own start configuration)


def _present(input):
    """Whether a job's inputs exist (resources are evaluated again once they do)."""
    return all(Path(f).exists() for f in input)


def shear_seconds(wildcards, input):
    """Expected one-core seconds of a shear run to strain_max, from the stiffness of its start
    state (the end of the next higher rate, or the packing): its plan's."""
    return runtime.shear_plan(**shear_plan_request(wildcards, input)).seconds


def quasistatic_seconds(wildcards, input):
    """Expected one-core seconds of a quasi-static run to strain_max."""
    return runtime.quasistatic_job_seconds(**quasistatic_plan_request(wildcards, input))


def time_limit(seconds):
    """Resource function: minutes of a job's time limit, growing with the attempt; a run
    that hits it is resubmitted (profile `retries`) and continues from its checkpoint."""

    def minutes(wildcards, input, attempt):
        expected = seconds(wildcards, input) if _present(input) else 0.0
        return runtime.time_limit_minutes(
            expected, attempt, factor=JOBS["time_limit_factor"],
            margin_minutes=JOBS["time_limit_margin_minutes"],
        )

    return minutes


def shear_mem_mb(wildcards, attempt):
    """MB: LAMMPS takes ~5 kB per particle; the rest is Snakemake, mpirun and launchers."""
    return (1000 + config["n_particles"] // 20) * attempt


# keys that say which runs exist, not how one runs: no run records them, so that adding a
# rate (or a near-field series) adds runs and reruns none; and the integrator keys, of which
# a run's settings hold its own law's (shear_plan_config), so that a change reruns only the
# runs of the laws it changes
GRID_KEYS = {"shear": ("rates", "law_rates", "integrator", "law_integrator", "dt_safety",
                       "dt_implicit", "adapt_tol")}


def provenance(*sections):
    """The config keys a job used, recorded in its HDF5 file and part of its settings param."""
    keys = ("campaign", "n_particles", "polydispersity", "radius_distribution", "packing")
    recorded = {key: config[key] for key in keys}
    for section in sections:
        grid = GRID_KEYS.get(section, ())
        recorded[section] = {k: v for k, v in config[section].items() if k not in grid}
    return recorded


def all_moduli():
    return [MODULUS.format(law=law, phi=phi) for law, phi in product(LAWS, PHIS)]


def all_run_files(name):
    return [f"{RUN_DIR.format(**run)}/{name}" for run in grid.flow_runs(config)]


# ---- what decides each LAMMPS job's result besides its input files: a param of wildcards
# only, since Snakemake compares no param derived from input or output files (the launcher
# arguments, which name them), so that a change of the job's code (CODE_HASH) or of a config
# key it reads reruns it


def _settings(job, **sections):
    return json.dumps({"code": CODE_HASH[job], **sections}, sort_keys=True)


def compress_settings(wildcards):
    return _settings("compress", packing={k: config["packing"][k] for k in ("dphi", "ftol_rel")},
                     rattler_contacts=config["statics"]["rattler_contacts"])


def statics_settings(wildcards):
    keys = ("ddelta", "dgamma", "nsteps", "rattler_contacts", "ftol_rel")
    return _settings("statics", statics={k: config["statics"][k] for k in keys})


def quasistatic_settings(wildcards):
    return _settings("quasistatic", run=provenance("quasistatic"),
                     checkpoint_minutes=JOBS["checkpoint_minutes"])


def shear_settings(wildcards):
    return _settings("shear", run=provenance("shear"), plan=shear_plan_config(wildcards.law))


# ---- launcher arguments of each LAMMPS job


def compress_start(wildcards):
    """Input function: the start of the compression to phi, the packing at the next lower phi
    of the campaign or, for the lowest, the hard-sphere packing (so that adding a phi above
    the others reruns no compression of theirs)."""
    phis = sorted(PHIS, key=float)
    if wildcards.phi not in phis:
        raise ValueError(f"phi {wildcards.phi} is not one of the campaign's phi {phis}")
    i = phis.index(wildcards.phi)
    if i == 0:
        return PACKING_LS.format(seed=wildcards.seed)
    return PACKING.format(law=wildcards.law, seed=wildcards.seed, phi=phis[i - 1])


def compress_params(wildcards, input, output):
    """Launcher arguments of the compression of one (law, seed) to one phi: its start file and
    target only (no list of every phi, which would rerun it when a phi is added)."""
    return job_args(
        "compress", "--input", f"{INPUTS}/in.compress", "--code-hash", CODE_HASH["compress"],
        "--rattler-contacts", config["statics"]["rattler_contacts"],
        inputs=INPUTS,
        data_in=input.start,
        law=law_args(wildcards.law),
        target=wildcards.phi,
        data_out=output.packing,
        dphi=config["packing"]["dphi"],
        ftol_rel=config["packing"]["ftol_rel"],
    )


def statics_params(wildcards, input, output):
    return job_args(
        "statics", "--input", f"{INPUTS}/in.statics", "--code-hash", CODE_HASH["statics"],
        "--elastic", output.elastic,
        "--rattler-contacts", config["statics"]["rattler_contacts"],
        inputs=INPUTS,
        data_in=input.packing,
        law=law_args(wildcards.law),
        ftol_rel=config["statics"]["ftol_rel"],
        ddelta=config["statics"]["ddelta"],
        dgamma=config["statics"]["dgamma"],
        nsteps=config["statics"]["nsteps"],
        out=output.protocol,
        contacts=output.contacts,
    )


def quasistatic_params(wildcards, input):
    """Launcher arguments of one quasi-static run."""
    run_dir = QS_DIR.format(**wildcards)
    attrs = {
        "law": wildcards.law,
        "phi": float(wildcards.phi),
        "seed": int(wildcards.seed),
        "n_particles": config["n_particles"],
        "relax": QUASISTATIC["relax"],
        "config": provenance("quasistatic"),
    }
    return job_args(
        "quasistatic", "--input", f"{INPUTS}/in.quasistatic", "--outdir", run_dir,
        "--start", input.packing, "--h5", f"{run_dir}/stress.h5",
        "--attrs", json.dumps(attrs),
        "--plan", json.dumps(quasistatic_plan_request(wildcards, input)),
        "--code-hash", CODE_HASH["quasistatic"], *QUASISTATIC_STOP.launcher_args(),
        data_in=input.packing,
        law=law_args(wildcards.law),
        inputs=INPUTS,
        dgamma=QUASISTATIC["dgamma"],
        relax=QUASISTATIC["relax"],
        ftol_rel=QUASISTATIC["ftol_rel"],
        outdir=run_dir,
    )


def shear_params(wildcards, input):
    """Launcher arguments of one shear run: its HDF5 attributes, stop rule, plan request and
    LAMMPS variables (the plan's own, rate, integrator, time step and chunks, are set when the
    job starts)."""
    run_dir = RUN_DIR.format(**wildcards)
    attrs = {
        "law": wildcards.law,
        "nearfield": wildcards.nearfield,
        "phi": float(wildcards.phi),
        "rate": float(wildcards.rate),
        "rate_units": RATE_UNITS,
        "seed": int(wildcards.seed),
        "n_particles": config["n_particles"],
        "config": provenance("shear"),
    }
    return job_args(
        "shear", "--input", f"{INPUTS}/in.shear", "--outdir", run_dir,
        "--start", input.start, "--h5", f"{run_dir}/stress.h5",
        "--attrs", json.dumps(attrs), "--plan", json.dumps(shear_plan_request(wildcards, input)),
        "--code-hash", CODE_HASH["shear"], *SHEAR_STOP.launcher_args(),
        data_in=input.start,
        law=law_args(wildcards.law),
        nearfield=nearfield_args(wildcards.nearfield),
        ghost_velocity=ghost_velocity(wildcards),
        strain_sample=SHEAR["strain_sample"],
        strain_step_max=SHEAR["strain_step_max"],
        fphi=SHEAR["fphi"],
        outdir=run_dir,
    )
