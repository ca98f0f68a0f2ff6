"""Snakemake adapter: every quasi-static run's HDF5 series -> quasistatic(_mean).csv."""

import pandas as pd

from analysis.campaign import quasistatic_record
from analysis.io import read_timeseries, write_table
from analysis.logs import configure_logging
from analysis.tables import quasistatic_mean

log = configure_logging(snakemake)
rows = [quasistatic_record(*read_timeseries(path)) for path in snakemake.input.timeseries]
table = pd.DataFrame(rows).sort_values(["law", "phi", "seed"])
log.info("%d quasi-static runs, %d stopped at strain_max", len(table),
         int((table["stop_reason"] == "strain_max").sum()))
write_table(table, snakemake.output.quasistatic)
write_table(quasistatic_mean(table), snakemake.output.quasistatic_mean)
