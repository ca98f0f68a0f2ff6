"""Snakemake adapter: hard-sphere close packing of one seed -> LAMMPS data file."""

from analysis.io import write_lammps_data
from analysis.logs import configure_logging
from analysis.packing import jammed_packing

log = configure_logging(snakemake)
p = snakemake.params
packing = jammed_packing(
    n=p.n_particles,
    polydispersity=p.polydispersity,
    distribution=p.distribution,
    seed=p.seed,
    growth_rate=p.growth_rate,
)
log.info(
    "seed %d: phi = %.6f (%s), box %.6f", p.seed, packing.phi, packing.status, packing.box_length
)
write_lammps_data(
    snakemake.output.data,
    packing.positions,
    packing.radii,
    packing.box_length,
    comment=f"Lubachevsky-Stillinger packing, seed {p.seed}, phi {packing.phi:.6f}",
)
