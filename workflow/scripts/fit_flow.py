"""Snakemake adapter: flow_mean.csv and statics.csv -> fits_hb.csv, fits_master.csv."""

from analysis.io import read_table, write_table
from analysis.tables import fits_hb, fits_master

flow_mean = read_table(snakemake.input.flow_mean)
statics = read_table(snakemake.input.statics)
hb = fits_hb(flow_mean)
write_table(hb, snakemake.output.hb)
write_table(fits_master(flow_mean, hb, statics), snakemake.output.master)
