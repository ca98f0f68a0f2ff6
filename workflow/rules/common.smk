# Shared helpers: the grid of the campaign, path patterns, input functions.
import json
import shlex
import sys
from itertools import product
from pathlib import Path

from analysis import runtime
from analysis.figure_names import FIGURE_NAMES


def fmt(x):
    """The one spelling of a number in paths and wildcards: 0.8 and 0.80 -> '0.8'."""
    return format(float(x), ".6g")


def check_config(cfg):
    """Consistency checks the schema cannot express; fail before any job runs."""
    phis = {fmt(p) for p in cfg["phi"]}
    nf = cfg["nearfield"]
    if (nf["ehd_phi"] or nf["mu"]) and nf["law"] not in cfg["laws"]:
        raise ValueError(
            f"config key 'nearfield.law' = {nf['law']!r} must be one of 'laws' {cfg['laws']}"
        )
    for key in ("ehd_phi", "mu_phi"):
        extra = sorted({fmt(p) for p in nf[key]} - phis)
        if extra:
            raise ValueError(
                f"config key 'nearfield.{key}' has phi {extra} not in 'phi' {sorted(phis)}"
            )
    sh = cfg["shear"]
    for key in ("law_rates", "law_integrator"):
        unknown = sorted(set(sh[key]) - set(cfg["laws"]))
        if unknown:
            raise ValueError(
                f"config key 'shear.{key}' names laws {unknown} not in 'laws' {cfg['laws']}"
            )
    for section in ("shear", "quasistatic"):
        stop = cfg[section]
        if stop["strain_steady_min"] > stop["strain_max"]:
            raise ValueError(
                f"config key '{section}.strain_steady_min' = {stop['strain_steady_min']} must "
                f"not exceed '{section}.strain_max' = {stop['strain_max']}"
            )
        if stop["strain_transient_min"] + stop["strain_steady_min"] > stop["strain_max"]:
            raise ValueError(
                f"config key '{section}.strain_transient_min' = {stop['strain_transient_min']}"
                f" plus '{section}.strain_steady_min' = {stop['strain_steady_min']} must not "
                f"exceed '{section}.strain_max' = {stop['strain_max']}"
            )
        window = stop["strain_window"]
        if window is not None and window >= stop["strain_max"]:
            raise ValueError(
                f"config key '{section}.strain_window' = {window} must be smaller than "
                f"'{section}.strain_max' = {stop['strain_max']}"
            )


check_config(config)

# every LAMMPS job goes through the launcher of the Python that runs snakemake (its
# LAMMPS module finds the plugin; a bare `mpirun` in a profile is the one of its MPI)
LAUNCH = f"{sys.executable} -m analysis.launcher"

# inputs live in the repository, results in the working directory (--directory)
INPUTS = str(Path(workflow.basedir) / "lammps_inputs")

CAMPAIGN = config["campaign"]
RESULTS = f"results/{CAMPAIGN}"
LOGS = f"logs/{CAMPAIGN}"
BENCH = f"benchmarks/{CAMPAIGN}"
SHEAR = config["shear"]
QUASISTATIC = config["quasistatic"]
JOBS = config["jobs"]
RATE_UNITS = SHEAR["rate_units"]
PHIS = sorted(fmt(p) for p in config["phi"])
SEEDS = [str(s) for s in config["seeds"]]
LAWS = list(config["laws"])


def rates_for(law):
    """The rates of a law, highest first (with chain_rates each starts from the previous one)."""
    rates = SHEAR["law_rates"].get(law, SHEAR["rates"])
    return [fmt(r) for r in sorted(rates, reverse=True)]


def stop_rule_args(section, chunk_strain):
    """Launcher options of the stop rule of a config section (shear or quasistatic), checked
    every ``chunk_strain``."""
    args = [
        "--chunk-strain", format(chunk_strain, ".10g"),
        "--precision", section["precision"],
        "--strain-steady-min", section["strain_steady_min"],
        "--strain-max", section["strain_max"],
        "--strain-transient-min", section["strain_transient_min"],
    ]
    if section["strain_window"] is not None:
        args += ["--strain-window", section["strain_window"]]
    return args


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


def flow_grid():
    """Every shear run as a dict of wildcards: the plain flow curves and the near-field series."""
    runs = [
        dict(law=law, nearfield="none", phi=phi) for law, phi in product(LAWS, PHIS)
    ]
    nf = config["nearfield"]
    runs += [dict(law=nf["law"], nearfield="ehd", phi=fmt(p)) for p in nf["ehd_phi"]]
    runs += [
        dict(law=nf["law"], nearfield=f"mu{fmt(mu)}", phi=fmt(p))
        for mu, p in product(nf["mu"], nf["mu_phi"])
    ]
    return [
        dict(run, rate=rate, seed=seed)
        for run in runs
        for rate in rates_for(run["law"])
        for seed in SEEDS
    ]


# ---- path patterns (Paramspace style: one folder level per grid axis)


def res(path):
    """A path under the campaign's results."""
    return f"{RESULTS}/{path}"


def logged(path):
    """The log (or benchmark) path mirroring a results path."""
    return path.replace(RESULTS, LOGS, 1)


def benched(path):
    return path.replace(RESULTS, BENCH, 1)


PACKING_LS = res("packings/seed~{seed}/ls.data")
PACKING = res("packings/law~{law}/seed~{seed}/phi~{phi}/packing.data")
STATICS_DIR = res("statics/law~{law}/phi~{phi}/seed~{seed}")
MODULUS = res("statics/law~{law}/phi~{phi}/modulus.json")
QS_DIR = res("quasistatic/law~{law}/phi~{phi}/seed~{seed}")
RUN_DIR = res(
    f"shear/law~{{law}}/nearfield~{{nearfield}}/phi~{{phi}}/rate_{RATE_UNITS}~{{rate}}/seed~{{seed}}"
)
TABLES = res("tables")
FIGURES = res("figures")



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
    rates = rates_for(wildcards.law)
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


def modulus_of(wildcards, input, needed_for):
    """The modulus G (E*) of a run's (law, phi), from its statics."""
    with open(input.modulus) as handle:
        modulus = json.load(handle)["G"]
    if not modulus > 0:
        raise ValueError(
            f"the modulus G of law={wildcards.law} phi={wildcards.phi} is {modulus} "
            f"({input.modulus}): every stretch axis of every seed rearranged plastically, "
            f"so {needed_for} cannot be set; use smaller statics.ddelta"
        )
    return modulus


def rate_estar(wildcards, input):
    """The applied rate eta_s*gdot/E* of a run (needs the modulus for rates in units of G)."""
    rate = float(wildcards.rate)
    if RATE_UNITS == "G":
        rate *= modulus_of(wildcards, input, "the rates in units of G")
    return format(rate, ".10g")


def integrator(wildcards, input):
    """The time integrator of a shear run (analysis/runtime.py, shear_integrator): its law's,
    forward Euler with a near-field drag and where the implicit step cannot win."""
    return runtime.shear_integrator(
        config, wildcards.law, wildcards.nearfield, float(rate_estar(wildcards, input)),
        int(wildcards.seed), input.modulus, input.get("previous"),
    )


def step_factor(chosen):
    """The time step of a shear run with integrator ``chosen``: dt_safety, the fraction of the
    stability bound (euler), or dt_implicit, G dt / eta_s (implicit)."""
    return SHEAR["dt_implicit"] if chosen == "implicit" else SHEAR["dt_safety"]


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
    state (the end of the next higher rate, or the packing)."""
    return runtime.shear_job_seconds(
        config, float(rate_estar(wildcards, input)), wildcards.nearfield, int(wildcards.seed),
        input.modulus, input.get("previous"), integrator=integrator(wildcards, input),
    )


def quasistatic_seconds(wildcards, input):
    """Expected one-core seconds of a quasi-static run to strain_max."""
    return runtime.quasistatic_job_seconds(config, int(wildcards.seed), input.modulus)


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


def chunk(section, seconds, wildcards, input):
    """Strain between the checkpoints of a run: strain_restart, halved until a chunk is
    expected to take at most jobs.checkpoint_minutes on one core."""
    return runtime.chunk_strain(section["strain_max"], seconds(wildcards, input),
                                section["strain_restart"], JOBS["checkpoint_minutes"])


def shear_mem_mb(wildcards, attempt):
    """MB: LAMMPS takes ~5 kB per particle; the rest is Snakemake, mpirun and launchers."""
    return (1000 + config["n_particles"] // 20) * attempt


# keys that say which runs exist, not how one runs: no run records them, so that adding a
# rate (or a near-field series) adds runs and reruns none; and the integrator keys, which
# each run records as its own integrator and step factor, so that a change reruns only the
# runs it changes
GRID_KEYS = {"shear": ("rates", "law_rates", "integrator", "law_integrator", "dt_safety",
                       "dt_implicit")}


def provenance(*sections):
    """The config keys a job used, recorded in its HDF5 file (and so part of its params)."""
    keys = ("campaign", "n_particles", "polydispersity", "radius_distribution", "packing")
    recorded = {key: config[key] for key in keys}
    for section in sections:
        grid = GRID_KEYS.get(section, ())
        recorded[section] = {k: v for k, v in config[section].items() if k not in grid}
    return recorded


def all_moduli():
    return [MODULUS.format(law=law, phi=phi) for law, phi in product(LAWS, PHIS)]


def all_run_files(name):
    return [f"{RUN_DIR.format(**run)}/{name}" for run in flow_grid()]


# ---- launcher arguments of each LAMMPS job


def compress_params(wildcards):
    return job_args(
        "compress", "--input", f"{INPUTS}/in.compress",
        inputs=INPUTS,
        data_in=PACKING_LS.format(**wildcards),
        law=law_args(wildcards.law),
        target=PHIS,
        outdir=res("packings/law~{law}/seed~{seed}").format(**wildcards),
        dphi=config["packing"]["dphi"],
        ftol_rel=config["packing"]["ftol_rel"],
    )


def statics_params(wildcards, input, output):
    return job_args(
        "statics", "--input", f"{INPUTS}/in.statics",
        inputs=INPUTS,
        data_in=input.packing,
        law=law_args(wildcards.law),
        ftol_rel=config["packing"]["ftol_rel"],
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
        *stop_rule_args(QUASISTATIC, chunk(QUASISTATIC, quasistatic_seconds, wildcards, input)),
        data_in=input.packing,
        law=law_args(wildcards.law),
        inputs=INPUTS,
        dgamma=QUASISTATIC["dgamma"],
        relax=QUASISTATIC["relax"],
        ftol_rel=QUASISTATIC["ftol_rel"],
        outdir=run_dir,
    )


def shear_params(wildcards, input):
    """Launcher arguments of one shear run: its HDF5 attributes, stop rule, LAMMPS variables."""
    run_dir = RUN_DIR.format(**wildcards)
    rate = rate_estar(wildcards, input)
    chunk_strain = chunk(SHEAR, shear_seconds, wildcards, input)
    chosen = integrator(wildcards, input)
    attrs = {
        "law": wildcards.law,
        "nearfield": wildcards.nearfield,
        "phi": float(wildcards.phi),
        "rate": float(wildcards.rate),
        "rate_units": RATE_UNITS,
        "seed": int(wildcards.seed),
        "n_particles": config["n_particles"],
        "rate_Estar": float(rate),
        "integrator": chosen,
        "dt_factor": step_factor(chosen),
        "config": provenance("shear"),
    }
    return job_args(
        "shear", "--input", f"{INPUTS}/in.shear", "--outdir", run_dir,
        "--start", input.start, "--h5", f"{run_dir}/stress.h5",
        "--attrs", json.dumps(attrs), *stop_rule_args(SHEAR, chunk_strain),
        data_in=input.start,
        law=law_args(wildcards.law),
        nearfield=nearfield_args(wildcards.nearfield),
        ghost_velocity=ghost_velocity(wildcards),
        rate=rate,
        strain_sample=SHEAR["strain_sample"],
        strain_restart=format(chunk_strain, ".10g"),
        integrator=chosen,
        dt_factor=step_factor(chosen),
        modulus=format(modulus_of(wildcards, input, "the implicit time step"), ".10g")
        if chosen == "implicit" else "0",
        strain_step_max=SHEAR["strain_step_max"],
        fphi=SHEAR["fphi"],
        outdir=run_dir,
    )
