# Stage 4: steady shear per (law, near-field model, phi, rate, seed), in chunks
# until the stop rule is met or strain_max is reached. A run killed midway
# resumes from its last whole checkpoint (analysis/checkpoint.py).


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
    resources:
        runtime=time_limit(shear_seconds),
        mem_mb=shear_mem_mb,
        # MPI ranks and their launcher: the profiles set them (profiles/*/config.yaml)
        tasks=1,
        mpi="mpirun",
    params:
        mpi=mpi_command,
        describe=describe("shear run", "law", "nearfield", "phi", "rate", "seed"),
        args=shear_params,
        settings=shear_settings,
    shell:
        f"{LAUNCH} --mpi '{{params.mpi}}' --log {{log}} --describe '{{params.describe}}'"
        " {params.args}"
