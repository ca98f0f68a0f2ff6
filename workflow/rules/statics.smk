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
    params:
        describe=describe("statics", "law", "phi", "seed"),
        args=statics_params,
        settings=statics_settings,
    shell:
        f"{LAUNCH} --log {{log}} --describe '{{params.describe}}' {{params.args}}"
        " && rm -f {output.protocol}.ref.dump"


rule modulus:
    input:
        protocols=statics_files("protocol.txt"),
        contacts=statics_files("contacts.dump"),
    output:
        modulus=MODULUS,
    log:
        logged(MODULUS.replace(".json", ".log")),
    params:
        seeds=SEEDS,
        rattler_contacts=config["statics"]["rattler_contacts"],
    script:
        "../scripts/modulus.py"
