"""Snakemake adapter: LAMMPS stress samples of one shear run -> HDF5 time series."""

import logging

from analysis.io import read_lammps_columns, write_timeseries
from analysis.provenance import run_attributes

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)
frame = read_lammps_columns(snakemake.input.stress, step_column="TimeStep")
attrs = run_attributes(
    run=snakemake.params.run,
    rate_estar=float(snakemake.params.rate_estar),
    config=snakemake.params.config,
)
write_timeseries(snakemake.output.timeseries, frame, attrs)
logging.info("%d samples, strain %.3f", len(frame), frame["strain"].iloc[-1])
