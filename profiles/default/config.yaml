# Local execution: snakemake reads profiles/default (beside the Snakefile) by default.
# Threads, resources and the executor live here, not in the science config.
cores: 2
rerun-incomplete: true   # a killed shear run resumes from its checkpoint
keep-going: true         # a failed run does not stop unrelated ones
printshellcmds: false
show-failed-logs: true
latency-wait: 5
# Shear runs in MPI: `tasks` ranks started by `mpi` (a bare mpirun is the mpich of
# the lammps wheel). 1 and 2 ranks agree to round-off; at small N one rank is fastest.
# Snakemake reserves `threads` cores per job: keep it equal to `tasks`. OpenMP is no
# alternative here: pair spg has no /omp style, and `-sf omp` only threads the
# neighbour lists, and it was far slower (docs/cluster.md).
set-threads:
  shear: 1
set-resources:
  shear:
    tasks: 1
    mpi: mpirun
