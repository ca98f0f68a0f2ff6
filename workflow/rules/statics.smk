# Stage 2: statics per (law, phi, seed): contacts, overlaps, the linear-response elastic
# constants (their isotropic shear modulus G sets the rates) and, as the paper's cross-check,
# the modulus from a quasi-static uniaxial stretch and a quasi-static shear.


rule statics:
    input:
        packing=PACKING,
    output:
        protocol=f"{STATICS_DIR}/protocol.txt",
        contacts=f"{STATICS_DIR}/contacts.dump",
        elastic=f"{STATICS_DIR}/elastic.json",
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
        elastic=statics_files("elastic.json"),
    output:
        modulus=MODULUS,
    log:
        logged(MODULUS.replace(".json", ".log")),
    params:
        seeds=SEEDS,
        rattler_contacts=config["statics"]["rattler_contacts"],
    script:
        "../scripts/modulus.py"
