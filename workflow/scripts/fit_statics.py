"""Snakemake adapter: statics.csv -> fits_statics.csv."""

from analysis.io import read_table, write_table
from analysis.logs import configure_logging
from analysis.statics_fits import fits_statics

log = configure_logging(snakemake)
fits = fits_statics(read_table(snakemake.input.statics))
log.info("%d statics fits", len(fits))
write_table(fits, snakemake.output.fits)
