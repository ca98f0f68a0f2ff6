"""Snakemake adapter: statics.csv -> fits_statics.csv."""

from analysis.io import read_table, write_table
from analysis.tables import fits_statics

write_table(fits_statics(read_table(snakemake.input.statics)), snakemake.output.fits)
