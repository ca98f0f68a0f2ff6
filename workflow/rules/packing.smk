# Stage 1: packings. Hard-sphere growth to close packing per seed, then per
# (law, seed, phi) a compression in LAMMPS from the packing at the next lower
# phi of the campaign (the hard-sphere packing for the lowest phi).


rule packing:
    output:
        data=PACKING_LS,
    log:
        logged(PACKING_LS.replace(".data", ".log")),
    benchmark:
        benched(PACKING_LS.replace(".data", ".tsv"))
    params:
        n_particles=config["n_particles"],
        polydispersity=config["polydispersity"],
        distribution=config["radius_distribution"],
        growth_rate=config["packing"]["growth_rate"],
        seed=lambda wildcards: int(wildcards.seed),
    script:
        "../scripts/packing.py"


rule compress:
    input:
        start=compress_start,
    output:
        packing=PACKING,
    log:
        logged(PACKING.replace("packing.data", "compress.log")),
    benchmark:
        benched(PACKING.replace("packing.data", "compress.tsv"))
    params:
        describe=describe("compression", "law", "seed", "phi"),
        args=compress_params,
        settings=compress_settings,
    shell:
        f"{LAUNCH} --log {{log}} --describe '{{params.describe}}' {{params.args}}"
