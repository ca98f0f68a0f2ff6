"""Snakemake adapter: every run's HDF5 time series and end state -> flow.csv, flow_mean.csv."""

import pandas as pd

from analysis.campaign import flow_record
from analysis.io import read_lammps_data, read_timeseries, write_table
from analysis.logs import configure_logging
from analysis.tables import flow_mean

log = configure_logging(snakemake)
rows = []
for series, final in zip(snakemake.input.timeseries, snakemake.input.final, strict=True):
    frame, attrs = read_timeseries(series)
    rows.append(
        flow_record(
            frame,
            attrs,
            read_lammps_data(final),
            ordering_threshold=snakemake.params.ordering_threshold,
        )
    )
flow = pd.DataFrame(rows).sort_values(["law", "nearfield", "mu", "phi", "rate_Estar", "seed"])
log.info("%d runs, %d ordered", len(flow), int(flow["ordered"].sum()))
write_table(flow, snakemake.output.flow)
write_table(flow_mean(flow), snakemake.output.flow_mean)
