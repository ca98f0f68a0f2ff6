# Stage 3: athermal quasi-static shear per (law, phi, seed), the zero-rate limit of
# the flow curve: affine tilt steps, each relaxed to mechanical equilibrium, until
# the stop rule is met or strain_max is reached. Its steady mean sigma_xy is the
# yield stress sigma_y that the fits and master curves are anchored at.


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
        "--attrs", json.dumps(attrs), *stop_rule_args(QUASISTATIC),
        data_in=input.packing,
        law=law_args(wildcards.law),
        inputs=INPUTS,
        dgamma=QUASISTATIC["dgamma"],
        relax=QUASISTATIC["relax"],
        ftol_rel=QUASISTATIC["ftol_rel"],
        outdir=run_dir,
    )


rule quasistatic:
    input:
        packing=PACKING,
    output:
        timeseries=f"{QS_DIR}/stress.h5",
        final=f"{QS_DIR}/final.data",
    log:
        logged(f"{QS_DIR}/lammps.log"),
    benchmark:
        benched(f"{QS_DIR}/lammps.tsv")
    conda:
        "../envs/spg.yaml"
    resources:
        runtime=quasistatic_runtime,
        mem_mb=shear_mem_mb,
        tasks=1,
        mpi="",
    params:
        mpi=mpi_command,
        describe=describe("quasi-static run", "law", "phi", "seed"),
        args=quasistatic_params,
    shell:
        "{LAUNCH} --mpi '{params.mpi}' --log {log} --describe '{params.describe}' {params.args}"
