"""Fault tolerance: killed shear runs and killed workflows continue, nothing is redone.

Both tests start from a copy of the reference campaign in which the low-rate shear run
(about 370,000 steps, checkpoints every 0.5 strain) and everything after it is missing,
as in a campaign that was interrupted in its last stage.

Tolerance: a resumed run is the uninterrupted one bit for bit. Every chunk, in both,
starts by reading the checkpoint just written, at the same strain (where LAMMPS sets up
again, recomputing the forces for the box that fix deform has just changed: the source of
the first-step discrepancy of lammps issue 2944). The test allows 1e-8 and 1e-9 of the
largest stress, so that it keeps its meaning on a LAMMPS whose restart files lose bits;
tests/plugin/test_resume.py holds the near-field runs to 1e-12.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from cluster_runner import (
    CONFIG,
    copy_workdir,
    kill_group,
    lammps_pids,
    load_config,
    log_of,
    run_dir,
    sigkill,
    snakemake,
    start_snakemake,
    table_targets,
    wait_for,
)

from analysis.io import read_timeseries

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

STRESSES = ["sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
SAMPLE_RTOL = 1e-8  # of the largest stress of the run
MEAN_RTOL = 1e-9
RUN = ["--cores", "2", "--configfile", str(CONFIG)]


@pytest.fixture
def interrupted(reference: Path, tmp_path: Path) -> Path:
    """The reference campaign without its low-rate run and what depends on it."""
    workdir = copy_workdir(reference, tmp_path / "campaign")
    low = run_dir(workdir, "cluster", "1e-06")
    for name in ("final.data", "stress.h5"):
        (low / name).unlink()
    for name in ("flow", "flow_mean", "fits_hb", "fits_master"):
        (workdir / "results" / "cluster" / "tables" / f"{name}.csv").unlink()
    return workdir


def kill_at_first_checkpoint(workdir: Path, whole_workflow: bool) -> tuple[int, str]:
    """Start the campaign, SIGKILL LAMMPS (or all) once the low rate has a checkpoint."""
    low = run_dir(workdir, "cluster", "1e-06")
    log = workdir / "killed.out"
    proc = start_snakemake(*table_targets("cluster"), *RUN, cwd=workdir, log=log)
    try:
        pids = wait_for(
            lambda: (low / "checkpoint.json").exists() and lammps_pids(workdir),
            timeout=300, what="the first checkpoint of the low-rate run",
        )
        if whole_workflow:
            kill_group(proc)
        else:
            sigkill(pids)
            proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            kill_group(proc)
    return proc.returncode, log.read_text()


def completed_files(workdir: Path) -> dict[Path, int]:
    return {
        path: path.stat().st_mtime_ns
        for path in (workdir / "results").rglob("*")
        if path.is_file()
        and not path.name.startswith("restart.")
        and path.name not in {"checkpoint.json", "samples.txt"}
    }


def assert_resumed_like_uninterrupted(workdir: Path, reference: Path) -> int:
    low = run_dir(workdir, "cluster", "1e-06")
    match = re.search(r"resumed from the checkpoint at step (\d+)", log_of(low).read_text())
    assert match and int(match.group(1)) > 0
    assert not (low / "checkpoint.json").exists()  # a finished run leaves no checkpoint
    resumed, _ = read_timeseries(low / "stress.h5")
    straight, _ = read_timeseries(run_dir(reference, "cluster", "1e-06") / "stress.h5")
    np.testing.assert_array_equal(resumed["TimeStep"], straight["TimeStep"])
    scale = np.abs(straight[STRESSES].to_numpy()).max()
    deviation = np.abs(resumed[STRESSES].to_numpy() - straight[STRESSES].to_numpy()).max()
    assert deviation <= SAMPLE_RTOL * scale, deviation / scale
    steady_from = straight["strain"].max() - load_config()["shear"]["strain_window"]
    for column in STRESSES:
        a = resumed.loc[resumed["strain"] >= steady_from, column].mean()
        b = straight.loc[straight["strain"] >= steady_from, column].mean()
        assert a == pytest.approx(b, rel=MEAN_RTOL, abs=MEAN_RTOL * scale), column
    return int(match.group(1))


def test_killed_lammps_continues_from_its_last_checkpoint(interrupted: Path, reference: Path):
    returncode, output = kill_at_first_checkpoint(interrupted, whole_workflow=False)
    assert returncode != 0
    assert re.search(
        r"shear run law=power1\.5 nearfield=none phi=0\.85 rate=1e-06 seed=1 failed "
        r"\(exit status \d+\): no ERROR in the log \(killed",
        output,
    ), output[-3000:]
    low = run_dir(interrupted, "cluster", "1e-06")
    # nothing that looks complete, the checkpoint kept
    assert not (low / "stress.h5").exists() and not (low / "final.data").exists()
    assert (low / "checkpoint.json").exists() and (low / "samples.txt").exists()
    result = snakemake(*table_targets("cluster"), *RUN, cwd=interrupted)
    assert result.returncode == 0, result.stdout[-4000:]
    assert assert_resumed_like_uninterrupted(interrupted, reference) > 0


def test_killed_workflow_reruns_only_what_is_missing(interrupted: Path, reference: Path):
    returncode, _ = kill_at_first_checkpoint(interrupted, whole_workflow=True)
    assert returncode == -9
    before = completed_files(interrupted)
    # a SIGKILLed Snakemake leaves its lock behind
    assert snakemake("--unlock", *RUN, cwd=interrupted).returncode == 0
    result = snakemake(*table_targets("cluster"), *RUN, cwd=interrupted)
    assert result.returncode == 0, result.stdout[-4000:]
    stats = result.stdout.split("Job stats:")[1].split("\n\n")[0]
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", stats, re.M))
    assert counts == {
        "shear": "1", "aggregate_flow": "1", "fit_flow": "1", "total": "3",
    }, stats
    for path, mtime in before.items():
        assert path.stat().st_mtime_ns == mtime, f"{path} was made again"
    assert_resumed_like_uninterrupted(interrupted, reference)
