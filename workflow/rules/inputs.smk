# Input functions of the LAMMPS rules.
from analysis import grid, runtime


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
