# Stage 3: athermal quasi-static shear per (law, phi, seed), the zero-rate limit of
# the flow curve: affine tilt steps, each relaxed to mechanical equilibrium, until
# the stop rule is met or strain_max is reached. Its steady mean sigma_xy is the
# yield stress sigma_y that the fits and master curves are anchored at.


rule quasistatic:
    input:
        packing=PACKING,
        modulus=MODULUS,
    output:
        timeseries=f"{QS_DIR}/stress.h5",
        final=f"{QS_DIR}/final.data",
    log:
        logged(f"{QS_DIR}/lammps.log"),
    benchmark:
        benched(f"{QS_DIR}/lammps.tsv")
    resources:
        runtime=time_limit(quasistatic_seconds),
        mem_mb=shear_mem_mb,
        tasks=1,
        mpi="",
    params:
        mpi=mpi_command,
        describe=describe("quasi-static run", "law", "phi", "seed"),
        args=quasistatic_params,
        settings=quasistatic_settings,
    shell:
        f"{LAUNCH} --mpi '{{params.mpi}}' --log {{log}} --describe '{{params.describe}}'"
        " {params.args}"
