"""Snakemake adapter: every run's HDF5 time series and end state -> flow.csv, flow_mean.csv."""

import logging

import pandas as pd

from analysis.campaign import flow_record
from analysis.io import read_lammps_data, read_timeseries, write_table
from analysis.tables import flow_mean

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)
rows = []
for series, final in zip(snakemake.input.timeseries, snakemake.input.final, strict=True):
    frame, attrs = read_timeseries(series)
    modulus = attrs["rate_Estar"] / attrs["rate"] if attrs["rate_units"] == "G" else None
    rows.append(
        flow_record(
            frame,
            attrs,
            read_lammps_data(final),
            ordering_threshold=snakemake.params.ordering_threshold,
            modulus=modulus,
        )
    )
flow = pd.DataFrame(rows).sort_values(["law", "nearfield", "mu", "phi", "rate_Estar", "seed"])
logging.info("%d runs, %d ordered", len(flow), int(flow["ordered"].sum()))
write_table(flow, snakemake.output.flow)
write_table(flow_mean(flow), snakemake.output.flow_mean)
