# What decides each LAMMPS job's result (its settings param, its provenance) and its
# launcher arguments.
import json
import shlex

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
        grid_keys = GRID_KEYS.get(section, ())
        recorded[section] = {k: v for k, v in config[section].items() if k not in grid_keys}
    return recorded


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


def job_args(*args, **variables):
    """The launcher's arguments, quoted for the shell: options, then LAMMPS -var values."""
    words = [str(a) for a in args]
    for name, value in variables.items():
        values = value if isinstance(value, list) else [value]
        words += ["--var", name, *(str(v) for v in values)]
    return " ".join(shlex.quote(w) for w in words)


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
