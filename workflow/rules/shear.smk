# Stage 3: steady shear per (law, near-field model, phi, rate, seed), then
# its HDF5 time series. A run killed midway resumes from its checkpoint
# (restart.lmp, kept beside the outputs with a signature of its inputs).


rule shear:
    input:
        unpack(shear_inputs),
    output:
        stress=f"{RUN_DIR}/stress.txt",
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
        law=law_params,
        nearfield=nearfield_params,
        ghost_velocity=ghost_velocity,
        rate=rate_estar,
        outdir=RUN_DIR,
        strain_total=SHEAR["strain_total"],
        strain_sample=SHEAR.get("strain_sample", 0.02),
        strain_restart=SHEAR.get("strain_restart", 1.0),
        dt_safety=SHEAR.get("dt_safety", 0.5),
        strain_step_max=SHEAR.get("strain_step_max", 1.0e-3),
        fphi=SHEAR.get("fphi", 0.01),
    shell:
        # resume only a checkpoint of this very run: same start state and parameters
        'sig="$(md5sum < {input.start} | cut -c1-32) {params.law} {params.nearfield} {params.rate}'
        ' {params.strain_sample} {params.fphi} {params.dt_safety} {params.strain_step_max}"; '
        "resume=0; "
        "if [ -f {params.outdir}/restart.lmp ] && [ -f {params.outdir}/samples.txt ]"
        ' && [ "$(cat {params.outdir}/signature 2>/dev/null)" = "$sig" ]; then resume=1;'
        " else rm -f {params.outdir}/restart.lmp {params.outdir}/samples.txt; fi; "
        'echo "$sig" > {params.outdir}/signature; '
        f'export PATH="{BIN}:$PATH"; '
        'launch="{resources.mpi}"; [ -z "$launch" ] || launch="$launch -n {resources.tasks}"; '
        f"$launch {LMP} -in {INPUTS}/in.shear"
        " -var data_in {input.start}"
        " -var law '{params.law}'"
        " -var nearfield '{params.nearfield}'"
        " -var ghost_velocity {params.ghost_velocity}"
        " -var rate {params.rate}"
        " -var strain_total {params.strain_total}"
        " -var strain_sample {params.strain_sample}"
        " -var strain_restart {params.strain_restart}"
        " -var dt_safety {params.dt_safety}"
        " -var strain_step_max {params.strain_step_max}"
        " -var fphi {params.fphi}"
        " -var outdir {params.outdir}"
        " -var resume $resume"
        " -log none"
        " > {log} 2>&1"
        " || {{ rc=$?; echo 'shear run law={wildcards.law} nearfield={wildcards.nearfield}"
        " phi={wildcards.phi} rate={wildcards.rate} seed={wildcards.seed} failed'"
        ' "(exit status $rc):"'
        " $(grep -m1 ERROR {log} || echo 'no ERROR in the log (killed by a signal, a time"
        " limit or out of memory?); its last line:' $(tail -n1 {log})) >&2; exit 1; }}; "
        "mv {params.outdir}/samples.txt {output.stress}; "
        "rm -f {params.outdir}/restart.lmp {params.outdir}/signature"


rule timeseries:
    input:
        unpack(shear_inputs),
        stress=f"{RUN_DIR}/stress.txt",
    output:
        timeseries=f"{RUN_DIR}/stress.h5",
    log:
        logged(f"{RUN_DIR}/timeseries.log"),
    conda:
        "../envs/spg.yaml"
    params:
        run=timeseries_params,
        rate_estar=rate_estar,
        config=config,
    script:
        "../scripts/timeseries.py"
