"""The campaign-wide progress line: jobs done, the estimates of the rest, the launcher's part."""

from __future__ import annotations

import json
import os
import stat
import sys
import time
from pathlib import Path

import pytest

from analysis import launcher, progress

NOW = time.mktime((2026, 12, 19, 12, 3, 55, 0, 0, -1))  # 12:03:55 local time


def _job(tmp_path: Path, rule: str, name: str, *, seconds: float | None = None,
         scheduled: bool = True, done: bool = False, bench: float | None = None) -> dict:
    """A plan entry of a job with one output ``<rule>/<name>.out`` (written if ``done``) and
    a benchmark file (written if ``bench``)."""
    output = tmp_path / "results" / rule / f"{name}.out"
    benchmark = tmp_path / "benchmarks" / rule / f"{name}.tsv"
    if done:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text("done")
    if bench is not None:
        benchmark.parent.mkdir(parents=True, exist_ok=True)
        benchmark.write_text("s\th:m:s\tmax_rss\n" f"{bench}\t0:00:01\t100.0\n")
    return {"rule": rule, "log": f"logs/{rule}/{name}.log", "outputs": [str(output)],
            "benchmark": str(benchmark), "scheduled": scheduled, "seconds": seconds}


def _finish(job: dict) -> None:
    Path(job["outputs"][0]).parent.mkdir(parents=True, exist_ok=True)
    Path(job["outputs"][0]).write_text("done")


@pytest.fixture
def line_file(tmp_path: Path) -> Path:
    return tmp_path / "logs" / "progress.txt"


def test_plan_counts_per_rule_and_estimates_from_each_source(tmp_path, line_file):
    jobs = [
        # two statics done in an earlier run (benchmarked 2 s and 4 s), one to run
        _job(tmp_path, "statics", "a", done=True, scheduled=False, bench=2.0),
        _job(tmp_path, "statics", "b", done=True, scheduled=False, bench=4.0),
        _job(tmp_path, "statics", "c"),
        # quasi-static runs: one with a runtime.py estimate, one without (no statics yet)
        _job(tmp_path, "quasistatic", "a", seconds=100.0),
        _job(tmp_path, "quasistatic", "b"),
        # a shear run not asked for by this run: counted, not estimated
        _job(tmp_path, "shear", "a", scheduled=False),
    ]
    line = progress.write_plan(line_file, jobs, cores=2, n_particles=400, started=NOW - 60,
                               now=NOW)
    assert line_file.read_text() == line + "\n"
    # statics: the median of the two benchmarks, 3 s; quasistatic a: runtime.py's 100 s;
    # quasistatic b: the default campaign's 49 s x N / 200 = 98 s; total 201 s on 2 cores
    # (100.5 s), and at least the longest job, 100 s
    assert line == (
        "12:03:55  2 of 6 jobs done (statics 2/3, quasistatic 0/2, shear 0/1); about 100 s "
        "left for this run's 3 jobs on 2 cores (statics: 1 at the median of 2 done (3.0 s); "
        "quasistatic: 1 by analysis/runtime.py to strain_max (an upper bound), 1 at the "
        "default campaign's 98 s per job)")
    # the times file starts empty, the plan holds the benchmarked seconds
    assert Path(progress.times_path(line_file)).read_text() == ""
    plan = json.loads(Path(progress.plan_path(line_file)).read_text())
    assert [job["measured"] for job in plan["jobs"]] == [2.0, 4.0, None, None, None, None]


def test_measured_times_calibrate_the_runtime_estimates(tmp_path, line_file):
    jobs = [_job(tmp_path, "quasistatic", name, seconds=100.0) for name in "abcd"]
    progress.write_plan(line_file, jobs, cores=1, n_particles=200, started=NOW - 60)
    # two runs done in this run, in 40 s and 60 s of their estimated 100 s: x 0.5
    for job, seconds in zip(jobs[:2], (40.0, 60.0), strict=True):
        _finish(job)
        progress.record(line_file, job["log"], seconds)
    line = progress.update(line_file, now=NOW)
    assert line == (
        "12:03:55  2 of 4 jobs done (quasistatic 2/4); about 100 s left for this run's 2 "
        "jobs on 1 core (quasistatic: 2 by analysis/runtime.py x 0.5 (the median "
        "measured/estimated of 2 done))")
    assert line_file.read_text() == line + "\n"


def test_median_of_this_runs_times_replaces_the_default(tmp_path, line_file):
    jobs = [_job(tmp_path, "shear", name) for name in "abcde"]
    progress.write_plan(line_file, jobs, cores=2, n_particles=200, started=NOW - 60)
    for job, seconds in zip(jobs[:3], (1.0, 3.0, 20.0), strict=True):
        _finish(job)
        progress.record(line_file, job["log"], seconds)
    line = progress.update(line_file, now=NOW)
    # two left at the median 3 s: 6 s on 2 cores, but at least one job's 3 s
    assert line.endswith("about 3.0 s left for this run's 2 jobs on 2 cores (shear: 2 at "
                         "the median of 3 done (3.0 s))")


def test_stale_outputs_of_a_scheduled_job_are_not_done(tmp_path, line_file):
    """A job this run reruns (its config changed) has outputs from before the start."""
    job = _job(tmp_path, "statics", "a", done=True)
    old = NOW - 3600
    os.utime(job["outputs"][0], (old, old))
    progress.write_plan(line_file, [job], cores=2, n_particles=200, started=NOW - 60)
    assert "0 of 1 jobs done" in line_file.read_text()
    _finish(job)  # rewritten now, after the start
    assert progress.update(line_file, now=NOW).endswith(
        "1 of 1 jobs done (statics 1/1); nothing left to run")


def test_a_run_of_part_of_the_campaign(tmp_path, line_file):
    jobs = [_job(tmp_path, "statics", "a"), _job(tmp_path, "shear", "a", scheduled=False)]
    progress.write_plan(line_file, jobs, cores=2, n_particles=200, started=NOW - 60)
    _finish(jobs[0])
    assert progress.update(line_file, now=NOW) == (
        "12:03:55  1 of 2 jobs done (statics 1/1, shear 0/1); this run's jobs are done "
        "(the rest was not asked for)")


def test_no_cores_gives_one_core_time(tmp_path, line_file):
    jobs = [_job(tmp_path, "quasistatic", name, seconds=600.0) for name in "ab"]
    progress.write_plan(line_file, jobs, cores=None, n_particles=200, started=NOW - 60)
    assert "about 20 min left for this run's 2 jobs on one core" in line_file.read_text()
    _finish(jobs[0])
    assert "about 10 min left for this run's 1 job on one core" in progress.update(line_file)


def test_a_note_ends_the_line(tmp_path, line_file):
    """onerror: the line says that the run stopped, with its jobs left."""
    progress.write_plan(line_file, [_job(tmp_path, "statics", "a")], cores=2, n_particles=200,
                        started=NOW - 60)
    assert progress.update(line_file, now=NOW, note="the run stopped with failed jobs") == (
        "12:03:55  0 of 1 jobs done (statics 0/1); about 2.1 s left for this run's 1 job on 2 "
        "cores (statics: 1 at the default campaign's 2.1 s per job); the run stopped with "
        "failed jobs")


def test_without_a_plan_nothing_is_written(line_file):
    assert progress.update(line_file) is None
    assert not line_file.exists()


def test_times_file_last_line_of_a_log_wins_and_torn_lines_are_skipped(tmp_path):
    path = tmp_path / "progress_times.tsv"
    path.write_text("logs/a.log\t1.5\nlogs/b.log\t2\nlogs/a.log\t3.25\nlogs/c.lo")
    assert progress.read_times(path) == {"logs/a.log": 3.25, "logs/b.log": 2.0}
    assert progress.read_times(tmp_path / "missing.tsv") == {}


def test_benchmark_seconds(tmp_path):
    path = tmp_path / "job.tsv"
    path.write_text("s\th:m:s\tmax_rss\n1.25\t0:00:01\t10\n2.75\t0:00:02\t10\n")
    assert progress.benchmark_seconds(path) == 2.0  # the mean over repeats
    path.write_text("garbage\n")
    assert progress.benchmark_seconds(path) is None
    assert progress.benchmark_seconds(tmp_path / "missing.tsv") is None


@pytest.mark.parametrize("seconds, text", [
    (0.44, "0.4 s"), (98.2, "98 s"), (1260, "21 min"), (11520, "3.2 h")])
def test_duration(seconds, text):
    assert progress.duration(seconds) == text


def test_an_update_takes_a_few_milliseconds(tmp_path, line_file):
    """The launcher updates the line after every job: a paper-scale plan of 500 jobs."""
    jobs = [_job(tmp_path, "shear", f"r{i}", seconds=10.0, done=i < 250) for i in range(500)]
    progress.write_plan(line_file, jobs, cores=64, n_particles=10000)
    for job in jobs[:250]:
        progress.record(line_file, job["log"], 9.0)
    start = time.perf_counter()
    for _ in range(10):
        progress.update(line_file)
    assert (time.perf_counter() - start) / 10 < 0.05  # typically 3-5 ms


def test_mpi_ranks():
    assert launcher.mpi_ranks("") == 1
    assert launcher.mpi_ranks("mpirun -n 4") == 4
    assert launcher.mpi_ranks("srun --mpi=pmi2 -np 8") == 8


@pytest.mark.parametrize("exit_status", [0, 3])
def test_launcher_updates_the_line_when_its_job_ends(tmp_path, line_file, monkeypatch,
                                                     exit_status):
    """A successful job's one-core seconds are recorded (wall x ranks); a failed job's are
    not, but the line is brought up to date either way, and the job's status is kept."""
    job = _job(tmp_path, "shear", "a", seconds=10.0)
    other = _job(tmp_path, "shear", "b", seconds=10.0)
    progress.write_plan(line_file, [job, other], cores=2, n_particles=200)
    # a stand-in for `python -m analysis.jobs ...`: writes the job's output, exits
    fake = tmp_path / "fake_python"
    output = Path(job["outputs"][0])
    fake.write_text(f"#!/bin/sh\nmkdir -p {output.parent}\nsleep 0.2\necho done > {output}\n"
                    f"exit {exit_status}\n")
    # and for `mpirun -n 2`: runs its command once
    mpirun = tmp_path / "fake_mpirun"
    mpirun.write_text('#!/bin/sh\nshift 2\nexec "$@"\n')
    for script in (fake, mpirun):
        script.chmod(script.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(sys, "executable", str(fake))
    log = tmp_path / job["log"]
    status = launcher.main(["--mpi", f"{mpirun} -n 2", "--progress", str(line_file), "--log",
                            str(log), "shear"])
    assert status == (0 if exit_status == 0 else 1)
    times = progress.read_times(progress.times_path(line_file))
    if exit_status == 0:
        assert list(times) == [os.path.normpath(str(log))]
        assert 0.4 <= times[os.path.normpath(str(log))] < 20  # wall x 2 ranks, in seconds
    else:
        assert times == {}
    assert "1 of 2 jobs done (shear 1/2)" in line_file.read_text()


def test_launcher_never_fails_a_job_for_its_progress_line(tmp_path, capsys):
    """An unreadable plan is a warning on standard error, not an exception."""
    line_file = tmp_path / "progress.txt"
    Path(progress.plan_path(line_file)).write_text(json.dumps({"version": 1}))
    launcher.report_progress(line_file, tmp_path / "job.log", 1.0)
    assert "progress line" in capsys.readouterr().err
