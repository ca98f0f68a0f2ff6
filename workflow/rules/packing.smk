# Stage 1: packings. Hard-sphere growth to close packing per seed, then per
# law a compression in LAMMPS through every phi of the campaign.


rule packing:
    output:
        data=PACKING_LS,
    log:
        logged(PACKING_LS.replace(".data", ".log")),
    benchmark:
        benched(PACKING_LS.replace(".data", ".tsv"))
    conda:
        "../envs/spg.yaml"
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
        data=PACKING_LS,
    output:
        packings=expand(PACKING, phi=PHIS, allow_missing=True),
    log:
        logged(res("packings/law~{law}/seed~{seed}/compress.log")),
    benchmark:
        benched(res("packings/law~{law}/seed~{seed}/compress.tsv"))
    conda:
        "../envs/spg.yaml"
    params:
        describe=describe("compression", "law", "seed"),
        args=compress_params,
    shell:
        f"{LAUNCH} --log {{log}} --describe '{{params.describe}}' {{params.args}}"
