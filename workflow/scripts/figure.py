"""Snakemake adapter: the campaign's tables -> one figure of the paper (PNG and PDF)."""

from pathlib import Path

from analysis import plots
from analysis.io import read_table, save_figure

tables = {name: read_table(path) for name, path in snakemake.input.items()}
figure = plots.make_figure(snakemake.wildcards.figure, tables)
save_figure(figure, Path(snakemake.output.png).with_suffix(""))
