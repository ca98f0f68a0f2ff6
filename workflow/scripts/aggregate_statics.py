"""Snakemake adapter: modulus.json of every (law, phi) -> statics.csv."""

import pandas as pd

from analysis.io import read_json, write_table
from analysis.logs import configure_logging

log = configure_logging(snakemake)
rows = [record for path in snakemake.input.moduli for record in read_json(path)["seeds"]]
log.info("%d packings", len(rows))
write_table(pd.DataFrame(rows).sort_values(["law", "phi", "seed"]), snakemake.output.statics)
