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
        "{LAUNCH} --log {log} --describe '{params.describe}' {params.args}"
