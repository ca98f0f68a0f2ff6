# Stage 2: statics per (law, phi, seed): contacts, overlaps and the shear
# modulus from a quasi-static uniaxial stretch and a quasi-static shear.


rule statics:
    input:
        packing=PACKING,
    output:
        protocol=STATICS_DIR + "/protocol.txt",
        contacts=STATICS_DIR + "/contacts.dump",
    log:
        STATICS_DIR.replace(RESULTS, LOGS) + "/lammps.log",
    benchmark:
        STATICS_DIR.replace(RESULTS, BENCH) + "/lammps.tsv"
    params:
        law=compress_law,
        ftol_rel=config["packing"]["ftol_rel"],
        ddelta=config["statics"]["ddelta"],
        dgamma=config["statics"]["dgamma"],
        nsteps=config["statics"]["nsteps"],
    shell:
        f"{LMP} -in lammps_inputs/in.statics"
        " -var inputs lammps_inputs"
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
        " || {{ echo 'statics law={wildcards.law} phi={wildcards.phi} seed={wildcards.seed} failed:' $(grep -m1 ERROR {log} || tail -n1 {log}) >&2; exit 1; }}"


def statics_protocols(wildcards):
    return [
        STATICS_DIR.format(law=wildcards.law, phi=wildcards.phi, seed=seed) + "/protocol.txt"
        for seed in SEEDS
    ]


def statics_contacts(wildcards):
    return [
        STATICS_DIR.format(law=wildcards.law, phi=wildcards.phi, seed=seed) + "/contacts.dump"
        for seed in SEEDS
    ]


rule modulus:
    input:
        protocols=statics_protocols,
        contacts=statics_contacts,
    output:
        modulus=MODULUS,
    log:
        MODULUS.replace(RESULTS, LOGS).replace(".json", ".log"),
    params:
        seeds=SEEDS,
        rattler_contacts=config["statics"].get("rattler_contacts", 4),
    script:
        "../scripts/modulus.py"
