"""Snakemake adapter: hard-sphere close packing of one seed -> LAMMPS data file."""

import logging

from analysis.io import write_lammps_data
from analysis.packing import jammed_packing

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)
p = snakemake.params
packing = jammed_packing(
    n=p.n_particles,
    polydispersity=p.polydispersity,
    distribution=p.distribution,
    seed=p.seed,
    growth_rate=p.growth_rate,
)
logging.info(
    "seed %d: phi = %.6f (%s), box %.6f", p.seed, packing.phi, packing.status, packing.box_length
)
write_lammps_data(
    snakemake.output.data,
    packing.positions,
    packing.radii,
    packing.box_length,
    comment=f"Lubachevsky-Stillinger packing, seed {p.seed}, phi {packing.phi:.6f}",
)
