# What the user sees: the plan of the campaign-wide progress line (analysis/progress.py),
# written when a run starts, and the summary or the pointer to the logs when it ends
# (analysis/summary.py). The line itself is brought up to date by the launcher at the end of
# every LAMMPS job (`--progress` in LAUNCH, common.smk).
from pathlib import Path

from snakemake.io import apply_wildcards

from analysis import grid, progress, runtime, summary

PROGRESS = f"{LOGS}/progress.txt"

# the LAMMPS jobs (those run by LAUNCH), the grid points of each, and the analysis/runtime.py
# estimate of its one-core seconds where there is one
LAMMPS_RULES = {
    "compress": (lambda: statics_points(), None),
    "statics": (lambda: statics_points(), None),
    "quasistatic": (lambda: statics_points(), quasistatic_seconds),
    "shear": (lambda: grid.flow_runs(config), shear_seconds),
}


def campaign_jobs():
    """Every LAMMPS job of the campaign (rule, outputs, log, benchmark), from the rules' own
    path patterns over the grid; jobs that share their outputs are one job."""
    jobs = {}
    for name, (points, _) in LAMMPS_RULES.items():
        spec = workflow.get_rule(name)
        outputs = [str(f) for f in spec.output]
        logs = [str(f) for f in spec.log]
        benchmark = str(spec.benchmark) if spec.benchmark else None
        for point in points():
            files = tuple(apply_wildcards(p, point) for p in outputs)
            jobs.setdefault(
                files,
                {
                    "rule": name,
                    "outputs": list(files),
                    "log": apply_wildcards(logs[0], point) if logs else None,
                    "benchmark": (
                        apply_wildcards(benchmark, point) if benchmark else None
                    ),
                    "scheduled": None,
                    "seconds": None,
                },
            )
    return jobs


def scheduled_estimates():
    """outputs -> estimated one-core seconds (None: none yet) of the LAMMPS jobs this run
    schedules, from Snakemake's DAG; None if the DAG cannot be read."""
    try:
        needrun = list(workflow.dag.needrun_jobs())
    except Exception as error:  # Snakemake internals: fall back to the files
        print(
            f"progress: this run's jobs unknown ({error}); counting the missing outputs"
        )
        return None
    scheduled, failed = {}, []
    for job in needrun:
        if job.rule.name not in LAMMPS_RULES:
            continue
        estimate = LAMMPS_RULES[job.rule.name][1]
        seconds = None
        if estimate is not None and all(Path(f).exists() for f in job.input):
            try:
                seconds = float(estimate(job.wildcards, job.input))
            except Exception as error:  # the fallbacks of analysis/progress.py apply
                failed.append(f"{job.rule.name} {dict(job.wildcards)}: {error}")
        scheduled[tuple(str(f) for f in job.output)] = seconds
    if failed:
        print(
            f"progress: no analysis/runtime.py estimate for {len(failed)} jobs ({failed[0]})"
        )
    return scheduled


def start_progress():
    """onstart: the plan of the run and its first progress line (never stops the run)."""
    try:
        jobs = campaign_jobs()
        scheduled = scheduled_estimates()
        for files, job in jobs.items():
            if scheduled is None:
                job["scheduled"] = not progress.outputs_done(files)
            else:
                job["scheduled"] = files in scheduled
                job["seconds"] = scheduled.get(files)
        try:
            cores = workflow.cores
        except Exception:  # no --cores (e.g. a cluster's --jobs)
            cores = None
        if not isinstance(cores, int) or cores > 100_000:  # "unlimited" on a cluster
            cores = None
        line = progress.write_plan(
            PROGRESS,
            list(jobs.values()),
            cores=cores,
            n_particles=config["n_particles"],
        )
        print(f"progress ({PROGRESS}): {line}")
    except Exception as error:  # a progress line is never worth a failed run
        print(f"progress: no plan written ({type(error).__name__}: {error})")
