# Shared settings of the workflow: the config checked, its constants, the wildcards, the
# rules that run on the submitting host; the helpers of the other rule files are in
# paths.smk (patterns, targets), inputs.smk (input functions), resources.smk (time and
# memory) and params.smk (what decides a job's result, its launcher arguments).
import sys
from pathlib import Path

from analysis import codehash
from analysis.grid import path_number
from analysis.stoprule import StopRule

def check_config(cfg):
    """Consistency checks the schema cannot express; fail before any job runs."""
    phis = {path_number(p) for p in cfg["phi"]}
    nf = cfg["nearfield"]
    if (nf["ehd_phi"] or nf["mu"]) and nf["law"] not in cfg["laws"]:
        raise ValueError(
            f"config key 'nearfield.law' = {nf['law']!r} must be one of 'laws' {cfg['laws']}"
        )
    for key in ("ehd_phi", "mu_phi"):
        extra = sorted({path_number(p) for p in nf[key]} - phis)
        if extra:
            raise ValueError(
                f"config key 'nearfield.{key}' has phi {extra} not in 'phi' {sorted(phis)}"
            )


check_config(config)

# every LAMMPS job goes through the launcher of the Python that runs snakemake (its
# LAMMPS module finds the plugin; a bare `mpirun` in a profile is the one of its MPI)
LAUNCH = f"{sys.executable} -m analysis.launcher --progress logs/{config['campaign']}/progress.txt"

# inputs live in the repository, results in the working directory (--directory)
INPUTS = str(Path(workflow.basedir) / "lammps_inputs")

# the code that decides each LAMMPS job's result, by content: a param of its rule, so that an
# edited input script or plugin source reruns exactly the jobs that read it
# (analysis/codehash.py)
CODE_HASH = {job: codehash.job_code_hash(job, Path(workflow.basedir))
             for job in codehash.JOB_SCRIPTS}

CAMPAIGN = config["campaign"]
RESULTS = f"results/{CAMPAIGN}"
LOGS = f"logs/{CAMPAIGN}"
BENCH = f"benchmarks/{CAMPAIGN}"
SHEAR = config["shear"]
QUASISTATIC = config["quasistatic"]
# the stop rules, which check themselves here, before any job (a bad one names its config
# keys); the strain between their checks is each run's plan
SHEAR_STOP = StopRule.from_config(SHEAR, "shear")
QUASISTATIC_STOP = StopRule.from_config(QUASISTATIC, "quasistatic")
JOBS = config["jobs"]
RATE_UNITS = SHEAR["rate_units"]
PHIS = sorted(path_number(p) for p in config["phi"])
SEEDS = [str(s) for s in config["seeds"]]
LAWS = list(config["laws"])


# on a cluster these run on the submitting host: they are short, and an aggregation
# or a plot is not worth a place in the queue
localrules:
    all,
    modulus,
    aggregate_statics,
    aggregate_quasistatic,
    aggregate_flow,
    fit_statics,
    fit_flow,
    figure,


wildcard_constraints:
    law=r"power[0-9.]+|piecewise",
    phi=r"[0-9.]+",
    seed=r"[0-9]+",
    rate=r"[0-9.e+-]+",
    nearfield=r"none|ehd|mu[0-9.e+-]+",


def describe(kind, *names):
    """Input function: the job named by its wildcards, for messages ('shear run law=... ')."""

    def text(wildcards):
        return " ".join([kind, *(f"{name}={wildcards[name]}" for name in names)])

    return text
