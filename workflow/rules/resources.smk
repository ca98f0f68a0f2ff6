# Resources of the LAMMPS jobs: their MPI launcher, expected wall time (time limits and
# checkpoint spacing, analysis/runtime.py) and memory.
from pathlib import Path

from analysis import runtime


def mpi_command(wildcards, resources):
    """The MPI launcher of a job and its rank count, from the profile; '' for one rank (a
    singleton MPI process: mpirun would add 0.15 s to every job)."""
    return f"{resources.mpi} -n {resources.tasks}" if resources.mpi and resources.tasks > 1 else ""


# expected wall time: from the stiffness of each run's own start configuration
def _present(input):
    """Whether a job's inputs exist (resources are evaluated again once they do)."""
    return all(Path(f).exists() for f in input)


def shear_seconds(wildcards, input):
    """Expected one-core seconds of a shear run to strain_max, from the stiffness of its start
    state (the end of the next higher rate, or the packing): its plan's."""
    return runtime.shear_plan(**shear_plan_request(wildcards, input)).seconds


def quasistatic_seconds(wildcards, input):
    """Expected one-core seconds of a quasi-static run to strain_max."""
    return runtime.quasistatic_job_seconds(**quasistatic_plan_request(wildcards, input))


def time_limit(seconds):
    """Resource function: minutes of a job's time limit, growing with the attempt; a run
    that hits it is resubmitted (profile `retries`) and continues from its checkpoint."""

    def minutes(wildcards, input, attempt):
        expected = seconds(wildcards, input) if _present(input) else 0.0
        return runtime.time_limit_minutes(
            expected, attempt, factor=JOBS["time_limit_factor"],
            margin_minutes=JOBS["time_limit_margin_minutes"],
        )

    return minutes


def shear_mem_mb(wildcards, attempt):
    """MB: LAMMPS takes ~5 kB per particle; the rest is Snakemake, mpirun and launchers."""
    return (1000 + config["n_particles"] // 20) * attempt
