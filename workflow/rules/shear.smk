# Stage 4: steady shear per (law, near-field model, phi, rate, seed), in chunks
# until the stop rule is met or strain_max is reached. A run killed midway
# resumes from its checkpoint (restart.lmp, kept beside the outputs with a
# signature of its inputs).


def shear_params(wildcards, input):
    """Launcher arguments of one shear run: its HDF5 attributes, stop rule, LAMMPS variables."""
    run_dir = RUN_DIR.format(**wildcards)
    rate = rate_estar(wildcards, input)
    attrs = {
        "law": wildcards.law,
        "nearfield": wildcards.nearfield,
        "phi": float(wildcards.phi),
        "rate": float(wildcards.rate),
        "rate_units": RATE_UNITS,
        "seed": int(wildcards.seed),
        "n_particles": config["n_particles"],
        "rate_Estar": float(rate),
        "config": provenance("shear", "nearfield"),
    }
    return job_args(
        "shear", "--input", f"{INPUTS}/in.shear", "--outdir", run_dir,
        "--start", input.start, "--h5", f"{run_dir}/stress.h5",
        "--attrs", json.dumps(attrs), *stop_rule_args(SHEAR),
        data_in=input.start,
        law=law_args(wildcards.law),
        nearfield=nearfield_args(wildcards.nearfield),
        ghost_velocity=ghost_velocity(wildcards),
        rate=rate,
        strain_sample=SHEAR["strain_sample"],
        strain_restart=SHEAR["strain_restart"],
        dt_safety=SHEAR["dt_safety"],
        strain_step_max=SHEAR["strain_step_max"],
        fphi=SHEAR["fphi"],
        outdir=run_dir,
    )


rule shear:
    input:
        unpack(shear_inputs),
    output:
        timeseries=f"{RUN_DIR}/stress.h5",
        final=f"{RUN_DIR}/final.data",
    log:
        logged(f"{RUN_DIR}/lammps.log"),
    benchmark:
        benched(f"{RUN_DIR}/lammps.tsv")
    conda:
        "../envs/spg.yaml"
    resources:
        runtime=shear_runtime,
        mem_mb=shear_mem_mb,
        # MPI ranks and their launcher: the profiles set them (profiles/*/config.yaml)
        tasks=1,
        mpi="mpirun",
    params:
        mpi=mpi_command,
        describe=describe("shear run", "law", "nearfield", "phi", "rate", "seed"),
        args=shear_params,
    shell:
        "{LAUNCH} --mpi '{params.mpi}' --log {log} --describe '{params.describe}' {params.args}"
