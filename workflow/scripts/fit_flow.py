"""Snakemake adapter: flow_mean.csv, statics.csv, quasistatic_mean.csv -> fits_hb.csv,
fits_master.csv (Herschel-Bulkley fits with free and quasi-static yields, master curves)."""

from analysis.flow_fits import fits_hb, fits_master
from analysis.io import read_table, write_table
from analysis.logs import configure_logging

log = configure_logging(snakemake)
flow_mean = read_table(snakemake.input.flow_mean)
statics = read_table(snakemake.input.statics)
quasistatic_mean = read_table(snakemake.input.quasistatic_mean)
windows = {"rate_G_max": snakemake.params.rate_G_max,
           "nearfield_rate_G_max": snakemake.params.nearfield_rate_G_max}
hb = fits_hb(flow_mean, quasistatic_mean, **windows)
log.info("%d Herschel-Bulkley fits, %d of them not made or at a bound", len(hb),
         int(hb["reason"].fillna("").ne("").sum()))
write_table(hb, snakemake.output.hb)
master = fits_master(flow_mean, hb, statics, quasistatic_mean, **windows)
log.info("%d master-curve fits", len(master))
write_table(master, snakemake.output.master)
