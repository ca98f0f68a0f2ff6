# SLURM execution through the executor plugin snakemake-executor-plugin-slurm
# (pinned in pyproject.toml). From the repository, on the submitting host:
#
#     snakemake --workflow-profile profiles/slurm [--configfile config/paper.yaml]
#
# It takes the place of the local profiles/default. (With `--profile profiles/slurm`
# Snakemake would still read profiles/default and let it override this one key by
# key, e.g. its `cores: 2` would cap the cores in flight on the cluster; add
# `--workflow-profile none` if you want it as a global profile.)
# Every job is one sbatch job; the rules listed in `localrules` (common.smk:
# aggregation, fits, figures, the HDF5 conversion) run on the submitting host.
# Threads, resources and the executor live here, not in the science config.
# Any key can be overridden on the command line, e.g.
#     --default-resources slurm_account=myproj slurm_partition=compute runtime=60 mem_mb=1000
# (a top-level key given on the command line replaces the whole key).

executor: slurm
jobs: 200                  # most SLURM jobs queued or running at once
local-cores: 2             # cores of the submitting host for the local rules
keep-going: true           # a failed run does not stop unrelated ones
rerun-incomplete: true     # a run killed midway is started again and resumes from its checkpoint
retries: 3                 # a failed job is resubmitted; `attempt` grows its runtime and memory
latency-wait: 60           # seconds to wait for outputs to appear on the shared file system
printshellcmds: false
show-failed-logs: true

# Partition and account of your cluster: uncomment and set (or pass them with
# --default-resources). Without them the executor takes the default partition
# and guesses the account.
default-resources:
  # slurm_partition: compute
  # slurm_account: myproject
  runtime: 60              # minutes, for the rules without an estimate of their own
  mem_mb: 2000

# Per rule. The shear and quasi-static rules bring their own estimates (analysis/runtime.py):
# runtime = (10 + 3x the expected one-core minutes) x the attempt, from the stiffness of
# each run's start configuration (config key jobs); mem_mb from N. On a partition whose MaxTime is
# shorter than the longest run, set `shear: runtime:` to that MaxTime: a run that
# hits the limit is resubmitted (retries) and continues from its last checkpoint.
set-threads:
  shear: 1                 # cores per MPI rank (sbatch --cpus-per-task)
set-resources:
  shear:
    tasks: 4               # MPI ranks (sbatch --ntasks; an MPI job needs at least 2)
    nodes: 1               # all ranks on one node, where mpirun starts them
    # the launcher: the mpirun (hydra) of the wheel's mpich. `srun --mpi=pmi2
    # --kill-on-bad-exit=1` would spread ranks over nodes, but with this mpich it
    # failed in MPI_Init in 2 of 12 starts on the test cluster (docs/cluster.md)
    mpi: mpirun
  compress:
    runtime: 240           # soft laws relax slowly (minutes per step at N = 10,000)
  statics:
    runtime: 240

# The status of the jobs: `squeue` works with and without SLURM accounting; the
# executor itself falls back to `sacct` where MinJobAge is too short for squeue
# to still list finished jobs. Without accounting (`sacct` disabled) the default
# `sacct` would never see a job finish and Snakemake would wait forever.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 20
slurm-requeue: true        # a preempted or failed-node job is requeued by SLURM; it resumes too
slurm-logdir: logs/slurm   # one log per SLURM job (kept for failed jobs)
