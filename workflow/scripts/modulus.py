"""Snakemake adapter: statics of every seed of one (law, phi) -> modulus.json."""

from analysis.campaign import modulus_summary, statics_record
from analysis.elastic import from_record
from analysis.io import read_contacts, read_json, read_statics_protocol, write_json
from analysis.logs import configure_logging

log = configure_logging(snakemake)
records = []
for seed, protocol, contacts, elastic in zip(
    snakemake.params.seeds,
    snakemake.input.protocols,
    snakemake.input.contacts,
    snakemake.input.elastic,
    strict=True,
):
    record = statics_record(
        read_statics_protocol(protocol),
        read_contacts(contacts),
        rattler_contacts=snakemake.params.rattler_contacts,
        elastic=from_record(read_json(elastic)),
    )
    records.append(
        {
            "law": snakemake.wildcards.law,
            "phi": float(snakemake.wildcards.phi),
            "seed": int(seed),
            **record,
        }
    )
    log.info("seed %s: %s", seed, record)
write_json(snakemake.output.modulus, {**modulus_summary(records), "seeds": records})
