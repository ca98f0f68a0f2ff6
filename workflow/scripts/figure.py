"""Snakemake adapter: the campaign's tables -> one figure of the paper (PNG and PDF).

Every named input is read as a table of that name (statics, flow_mean, fits_statics, fits_hb,
fits_master, quasistatic_mean); :func:`analysis.plots.make_figure` takes what the figure needs
and uses quasistatic_mean where it is given.
"""

from pathlib import Path

from analysis import plots
from analysis.io import read_table, save_figure
from analysis.logs import configure_logging

log = configure_logging(snakemake)
tables = {name: read_table(path) for name, path in snakemake.input.items()}
figure = plots.make_figure(snakemake.wildcards.figure, tables)
png, pdf = save_figure(figure, Path(snakemake.output.png).with_suffix(""))
log.info("wrote %s and %s", png, pdf)
