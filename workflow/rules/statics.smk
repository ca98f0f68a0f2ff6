# Stage 2: statics per (law, phi, seed): contacts, overlaps and the shear
# modulus from a quasi-static uniaxial stretch and a quasi-static shear.


rule statics:
    input:
        packing=PACKING,
    output:
        protocol=f"{STATICS_DIR}/protocol.txt",
        contacts=f"{STATICS_DIR}/contacts.dump",
    log:
        logged(f"{STATICS_DIR}/lammps.log"),
    benchmark:
        benched(f"{STATICS_DIR}/lammps.tsv")
    conda:
        "../envs/spg.yaml"
    params:
        law=law_params,
        ftol_rel=config["packing"]["ftol_rel"],
        ddelta=config["statics"]["ddelta"],
        dgamma=config["statics"]["dgamma"],
        nsteps=config["statics"]["nsteps"],
    shell:
        f"{LMP} -in {INPUTS}/in.statics"
        f" -var inputs {INPUTS}"
        " -var data_in {input.packing}"
        " -var law '{params.law}'"
        " -var ftol_rel {params.ftol_rel}"
        " -var ddelta {params.ddelta}"
        " -var dgamma {params.dgamma}"
        " -var nsteps {params.nsteps}"
        " -var out {output.protocol}"
        " -var contacts {output.contacts}"
        " -log none"
        " > {log} 2>&1"
        " && rm -f {output.protocol}.ref.dump"
        " || {{ echo 'statics law={wildcards.law} phi={wildcards.phi} seed={wildcards.seed}"
        " failed:' $(grep -m1 ERROR {log} || tail -n1 {log}) >&2; exit 1; }}"


rule modulus:
    input:
        protocols=statics_files("protocol.txt"),
        contacts=statics_files("contacts.dump"),
    output:
        modulus=MODULUS,
    log:
        logged(MODULUS.replace(".json", ".log")),
    conda:
        "../envs/spg.yaml"
    params:
        seeds=SEEDS,
        rattler_contacts=config["statics"].get("rattler_contacts", 4),
    script:
        "../scripts/modulus.py"
