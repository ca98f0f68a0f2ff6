"""Snakemake adapter: every run's HDF5 time series and end state -> flow.csv, flow_mean.csv."""

import pandas as pd

from analysis.campaign import flow_record
from analysis.io import read_json, read_lammps_data, read_timeseries, write_table
from analysis.logs import configure_logging
from analysis.tables import flow_mean

log = configure_logging(snakemake)
# G of every (law, phi): the modulus the rates in units of G were set from
moduli = {}
for path in snakemake.input.moduli:
    summary = read_json(path)
    seeds = summary["seeds"]
    moduli[seeds[0]["law"], round(seeds[0]["phi"], 6)] = summary["G"]
rows = []
for series, final in zip(snakemake.input.timeseries, snakemake.input.final, strict=True):
    frame, attrs = read_timeseries(series)
    rows.append(
        flow_record(
            frame,
            attrs,
            read_lammps_data(final),
            ordering_threshold=snakemake.params.ordering_threshold,
            modulus=moduli[attrs["law"], round(attrs["phi"], 6)],
        )
    )
flow = pd.DataFrame(rows).sort_values(["law", "nearfield", "mu", "phi", "rate_Estar", "seed"])
log.info("%d runs, %d ordered", len(flow), int(flow["ordered"].sum()))
write_table(flow, snakemake.output.flow)
write_table(flow_mean(flow), snakemake.output.flow_mean)
