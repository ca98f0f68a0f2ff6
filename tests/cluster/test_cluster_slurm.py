"""The campaign on a real SLURM cluster (localhost) through the profile profiles/slurm.

Every compute job goes through sbatch and the shear runs start 2 MPI ranks with mpirun.
Time limits are 1 minute x the attempt; the LAMMPS of the low-rate run is paused after its
first checkpoint, so that SLURM itself ends it at its limit (state TIMEOUT, reason
TimeLimit), and the profile's retries resubmit it with a limit of 2 minutes, to continue
from there. The tables must equal those of the local, uninterrupted, one-rank run.
"""

from __future__ import annotations

import re
import signal
import time
from pathlib import Path

import pandas as pd
import pytest
from cluster_runner import (
    REPO,
    kill_group,
    lammps_pids,
    load_config,
    log_of,
    read_tables,
    run_dir,
    signal_all,
    start_snakemake,
    table_targets,
    wait_for,
    write_config,
)

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

REMOTE_RULES = {"packing", "compress", "statics", "quasistatic", "shear"}


@pytest.fixture(scope="module")
def slurm_run(slurm, reference, tmp_path_factory) -> tuple[Path, str]:
    """The campaign under SLURM with time limits of 1 minute x the attempt; the low-rate run
    is paused (SIGSTOP) after its first checkpoint, as a job far slower than its estimate
    would be, until SLURM ends it at its time limit."""
    workdir = tmp_path_factory.mktemp("slurm")
    config = load_config()
    config["jobs"].update(time_limit_factor=1e-3, time_limit_margin_minutes=0)
    configfile = write_config(workdir / "config_slurm.yaml", config)
    log = workdir / "snakemake.out"
    proc = start_snakemake(
        *table_targets("cluster"),
        "--workflow-profile", str(REPO / "profiles" / "slurm"),
        "--configfile", str(configfile),
        "--jobs", "2",
        "--slurm-init-seconds-before-status-checks", "1",
        # the node has 2 cores: 2 ranks per shear run (a top-level key given here
        # replaces the profile's, so the other shear resources are repeated)
        "--set-resources", "shear:tasks=2", "shear:nodes=1", "shear:mpi=mpirun",
        cwd=workdir, log=log, env=slurm.env,
    )
    try:
        low = run_dir(workdir, "cluster", "1e-06")
        pids = wait_for(
            lambda: (low / "checkpoint.json").exists() and lammps_pids(workdir),
            timeout=400, what="the first checkpoint of the low-rate run under SLURM",
        )
        signal_all(pids, signal.SIGSTOP)
        deadline = time.monotonic() + 600
        while proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.5)
    finally:
        if proc.poll() is None:
            kill_group(proc)
    output = log.read_text()
    assert proc.returncode == 0, output[-6000:] + slurm.logs()
    return workdir, output


def submissions(output: str) -> dict[str, str]:
    """SLURM job id -> rule, from Snakemake's 'submitted with SLURM jobid' lines."""
    found = re.findall(r"submitted with SLURM jobid (\d+) \(log: \S*/rule_(\w+?)/", output)
    return {jobid: rule for jobid, rule in found}


def test_compute_jobs_went_through_sbatch(slurm, slurm_run):
    _, output = slurm_run
    jobs = submissions(output)
    assert set(jobs.values()) == REMOTE_RULES, jobs  # aggregation and fits ran locally
    # two shear runs and the resubmission of the one that reached its time limit
    assert sorted(jobs.values()).count("shear") == 3
    known = slurm.jobs()
    states = {jobid: known[jobid][0] for jobid in jobs}
    assert sorted(states.values()) == ["COMPLETED"] * (len(jobs) - 1) + ["TIMEOUT"], states
    assert len({known[jobid][1] for jobid in jobs}) == 1  # one run of Snakemake


def test_slurm_ended_the_slow_run_at_its_time_limit_and_gave_the_retry_a_longer_one(
        slurm, slurm_run):
    _, output = slurm_run
    shear = sorted((int(j) for j, rule in submissions(output).items() if rule == "shear"))
    details = {jobid: slurm.show_job(str(jobid)) for jobid in shear}
    ended = [j for j, d in details.items() if d["JobState"] == "TIMEOUT"]
    assert len(ended) == 1, details
    assert details[ended[0]]["Reason"] == "TimeLimit", details[ended[0]]
    assert details[ended[0]]["TimeLimit"] == "00:01:00"
    retry = details[shear[-1]]
    assert shear[-1] > ended[0] and retry["JobState"] == "COMPLETED"
    assert retry["TimeLimit"] == "00:02:00"  # attempt 2: twice the first limit


def test_shear_runs_used_two_mpi_ranks(slurm_run):
    workdir, _ = slurm_run
    for rate in ("0.1", "1e-06"):
        assert "with 2 MPI tasks" in log_of(run_dir(workdir, "cluster", rate)).read_text()


def test_killed_run_was_resubmitted_and_resumed(slurm_run):
    workdir, output = slurm_run
    low = run_dir(workdir, "cluster", "1e-06")
    log = log_of(low).read_text()
    match = re.search(r"resumed from the checkpoint at step (\d+)", log)
    assert match and int(match.group(1)) > 0, log[-3000:]
    assert "TIMEOUT" in output and not (low / "checkpoint.json").exists()


def test_tables_equal_those_of_the_local_run(slurm_run, reference):
    workdir, _ = slurm_run
    local, cluster = read_tables(reference, "cluster"), read_tables(workdir, "cluster")
    for name, table in local.items():
        # 2 ranks and a resume against 1 rank uninterrupted: the same within round-off
        pd.testing.assert_frame_equal(cluster[name], table, check_exact=False, rtol=1e-8)
