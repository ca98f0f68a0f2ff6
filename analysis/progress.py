"""The campaign-wide progress line: LAMMPS jobs done, and about how long the rest will take.

Snakemake has no hook that runs after each job, so the line is rewritten by the one launcher
that every LAMMPS job goes through (``python -m analysis.launcher --progress FILE``, at the end
of each job), and by the Snakefile's ``onstart:`` (which writes the plan first) and
``onsuccess:``/``onerror:`` handlers::

    12:03:55  73 of 412 jobs done (compress 8/8, statics 32/32, quasistatic 16/32, shear
    17/340); about 21 min left for this run's 339 jobs on 2 cores (quasistatic: 16 at the
    median of 16 done (52 s); shear: 323 by analysis/runtime.py x 0.71 (the median
    measured/estimated of 17 done))

(one line). Its files, beside ``FILE`` in the campaign's logs folder ``logs/<campaign>/``:

- ``progress.txt`` (``FILE``): the line, replaced atomically (a temporary file and
  :func:`os.replace`), so that launchers ending at the same time never leave a torn line;
- ``progress_plan.json`` (:func:`plan_path`): every LAMMPS job of the campaign (rule, log,
  outputs, benchmark file), whether this run schedules it, and its estimated one-core
  seconds, written once at ``onstart:`` (:func:`write_plan`);
- ``progress_times.tsv`` (:func:`times_path`): one line ``log<TAB>seconds`` appended by
  each launcher whose job succeeded (its one-core seconds: wall time x MPI ranks), emptied at
  ``onstart:``.

A job is done when all its outputs exist (and, if this run schedules it, were written after
the run started). Its estimated one-core seconds, best first ("what the estimate rests on"
is named in the line):

1. ``analysis/runtime.py``: the estimate to strain_max of a shear or quasi-static run whose
   inputs (the statics' ``modulus.json``, the previous rate's ``stress.h5``) existed at
   ``onstart:``, times the median ratio measured/estimated of the runs of that rule done in
   this run once there are any (most stop by precision before strain_max);
2. the median measured one-core seconds of the done jobs of the same rule (Snakemake's
   benchmark files of earlier runs, the launchers' times of this one);
3. :data:`DEFAULT_SECONDS`, per job of the default campaign (N = 200), scaled by N / 200.

The time left is the sum of the estimates of this run's jobs not done, divided by the cores,
and at least the longest of them. It counts LAMMPS jobs only (the aggregation, fits and
figures take seconds).

This module imports nothing beyond :mod:`json`, :mod:`os` and :mod:`time`, and an update
reads one JSON file and one short text file and checks the outputs' existence: a few
milliseconds, after every job.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Mapping, Sequence

#: One-core seconds per job of the default campaign (N = 200, 2 cores, commit 5aa0217:
#: bench/campaign_overhead.out, the benchmarked seconds of each stage over its jobs; compress:
#: the packings stage, 48 s for 2 hard-sphere packings and 8 compressions through 4 phi each,
#: taken as a job's start-up and one phi step). The last resort, until a job of the rule is
#: done.
DEFAULT_SECONDS: Mapping[str, float] = {
    "compress": 2.0, "statics": 2.1, "quasistatic": 49.0, "shear": 1.1,
}
#: N of the campaign that :data:`DEFAULT_SECONDS` were measured on.
DEFAULT_N = 200
#: Version of the plan's format.
PLAN_VERSION = 1

PathLike = str | os.PathLike[str]


def plan_path(progress: PathLike) -> str:
    """The plan beside the progress file ``progress``."""
    return os.path.join(os.path.dirname(os.fspath(progress)), "progress_plan.json")


def times_path(progress: PathLike) -> str:
    """The launchers' measured times beside the progress file ``progress``."""
    return os.path.join(os.path.dirname(os.fspath(progress)), "progress_times.tsv")


def _atomic_write(path: PathLike, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path`` and move it onto ``path``."""
    path = os.fspath(path)
    folder = os.path.dirname(path) or "."
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.tmp")
    with open(tmp, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


def benchmark_seconds(path: PathLike) -> float | None:
    """Wall seconds of a job from its Snakemake benchmark file (column ``s``, the mean over
    repeats); None if the file is missing or unreadable."""
    try:
        with open(path) as handle:
            lines = [line.split("\t") for line in handle.read().splitlines() if line.strip()]
        column = lines[0].index("s")
        values = [float(fields[column]) for fields in lines[1:]]
    except (OSError, ValueError, IndexError):
        return None
    return sum(values) / len(values) if values else None


def outputs_done(outputs: Iterable[str], since: float | None = None) -> bool:
    """Whether every file of ``outputs`` exists (and was modified at or after ``since``)."""
    for path in outputs:
        try:
            mtime = os.stat(path).st_mtime
        except OSError:
            return False
        if since is not None and mtime < since:
            return False
    return True


def write_plan(progress: PathLike, jobs: Sequence[Mapping[str, object]], *, cores: int | None,
               n_particles: int, started: float | None = None,
               now: float | None = None) -> str:
    """Write the plan of a run and its first progress line; empty the times file.

    Parameters
    ----------
    progress
        The progress file (``logs/<campaign>/progress.txt``).
    jobs
        Every LAMMPS job of the campaign: ``rule``, ``log``, ``outputs`` (list of paths),
        ``benchmark`` (path or None), ``scheduled`` (whether this run will run it) and
        ``seconds`` (:mod:`analysis.runtime`'s one-core estimate, or None). The measured
        seconds of the jobs done already are read here from their benchmark files.
    cores
        Cores of the run (Snakemake's ``--cores``), or None if unknown.
    n_particles
        N of the campaign, to scale :data:`DEFAULT_SECONDS`.
    started
        Start of the run (seconds since the epoch); now by default.
    now
        The time of the line (seconds since the epoch); now by default.

    Returns
    -------
    str
        The progress line written.
    """
    started = time.time() if started is None else started
    entries = []
    for job in jobs:
        entry = {key: job.get(key) for key in ("rule", "log", "benchmark", "seconds")}
        entry["outputs"] = [os.fspath(p) for p in job["outputs"]]
        entry["scheduled"] = bool(job.get("scheduled", True))
        done = outputs_done(entry["outputs"])
        entry["measured"] = (benchmark_seconds(entry["benchmark"])
                             if done and entry["benchmark"] else None)
        if done and not entry["scheduled"]:
            entry["seconds"] = None  # not needed: it will not run
        entries.append(entry)
    plan = {"version": PLAN_VERSION, "started": started, "cores": cores,
            "n_particles": n_particles, "jobs": entries}
    _atomic_write(plan_path(progress), json.dumps(plan))
    _atomic_write(times_path(progress), "")
    return update(progress, now) or ""


def record(progress: PathLike, log: PathLike, seconds: float) -> None:
    """Append the one-core ``seconds`` of the job with log ``log`` to the times file (one
    short line written by one ``write`` in append mode, so that launchers ending together do
    not interleave)."""
    line = f"{os.path.normpath(os.fspath(log))}\t{seconds:.3f}\n"
    fd = os.open(times_path(progress), os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def read_times(path: PathLike) -> dict[str, float]:
    """log -> one-core seconds from a times file (the last line of a log wins: a retried
    job); a missing file or a torn line is skipped."""
    times: dict[str, float] = {}
    try:
        with open(path) as handle:
            lines = handle.read().splitlines()
    except OSError:
        return times
    for line in lines:
        fields = line.split("\t")
        try:
            times[fields[0]] = float(fields[1])
        except (IndexError, ValueError):
            continue
    return times


def _median(values: Sequence[float]) -> float:
    ordered = sorted(values)
    middle = len(ordered) // 2
    return ordered[middle] if len(ordered) % 2 else 0.5 * (ordered[middle - 1] + ordered[middle])


def duration(seconds: float) -> str:
    """'0.4 s', '98 s', '21 min', '3.2 h'."""
    if seconds < 9.95:
        return f"{seconds:.1f} s"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 120 * 60:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def estimates(plan: dict, done: Sequence[bool],
              times: Mapping[str, float]) -> tuple[list[float | None], list[str]]:
    """Estimated one-core seconds of the jobs of ``plan`` (None for those done or not
    scheduled), and per rule the words saying what they rest on (module docstring).

    Parameters
    ----------
    plan
        The plan (:func:`write_plan`).
    done
        Per job of the plan, whether it is done.
    times
        log -> measured one-core seconds of the jobs done in this run (:func:`read_times`).
    """
    jobs = plan["jobs"]
    measured: dict[str, list[float]] = {}
    ratios: dict[str, list[float]] = {}
    for job, finished in zip(jobs, done, strict=True):
        if not finished:
            continue
        seconds = times.get(os.path.normpath(job["log"])) if job["log"] else None
        if seconds is None:
            seconds = job.get("measured")
        elif job.get("seconds"):
            ratios.setdefault(job["rule"], []).append(seconds / job["seconds"])
        if seconds is not None:
            measured.setdefault(job["rule"], []).append(seconds)
    scale = plan.get("n_particles", DEFAULT_N) / DEFAULT_N
    out: list[float | None] = []
    bases: dict[str, dict[str, int]] = {}
    for job, finished in zip(jobs, done, strict=True):
        if finished or not job["scheduled"]:
            out.append(None)
            continue
        rule = job["rule"]
        if job.get("seconds") is not None:
            if ratios.get(rule):
                ratio = _median(ratios[rule])
                basis = (f"by analysis/runtime.py x {ratio:.2g} (the median measured/estimated"
                         f" of {len(ratios[rule])} done)")
            else:
                ratio, basis = 1.0, "by analysis/runtime.py to strain_max (an upper bound)"
            value = job["seconds"] * ratio
        elif measured.get(rule):
            value = _median(measured[rule])
            basis = f"at the median of {len(measured[rule])} done ({duration(value)})"
        else:
            value = DEFAULT_SECONDS.get(rule, 1.0) * scale
            basis = f"at the default campaign's {duration(value)} per job"
        out.append(value)
        counts = bases.setdefault(rule, {})
        counts[basis] = counts.get(basis, 0) + 1
    words = [f"{rule}: " + ", ".join(f"{n} {basis}" for basis, n in counts.items())
             for rule, counts in bases.items()]
    return out, words


def progress_line(plan: dict, done: Sequence[bool], times: Mapping[str, float],
                  now: float | None = None, note: str | None = None) -> str:
    """The progress line of ``plan`` with the jobs ``done`` (module docstring), and ``note``
    at its end."""
    line = _progress_line(plan, done, times, now)
    return f"{line}; {note}" if note else line


def _progress_line(plan: dict, done: Sequence[bool], times: Mapping[str, float],
                   now: float | None) -> str:
    now = time.time() if now is None else now
    jobs = plan["jobs"]
    per_rule: dict[str, list[int]] = {}
    for job, finished in zip(jobs, done, strict=True):
        counts = per_rule.setdefault(job["rule"], [0, 0])
        counts[0] += bool(finished)
        counts[1] += 1
    n_done = sum(bool(d) for d in done)
    rules = ", ".join(f"{rule} {d}/{n}" for rule, (d, n) in per_rule.items())
    head = (f"{time.strftime('%H:%M:%S', time.localtime(now))}  {n_done} of {len(jobs)} jobs"
            f" done ({rules})")
    seconds, words = estimates(plan, done, times)
    left = [s for s in seconds if s is not None]
    if not left:
        if n_done == len(jobs):
            return f"{head}; nothing left to run"
        return f"{head}; this run's jobs are done (the rest was not asked for)"
    cores = plan.get("cores")
    if cores:
        wall = max(sum(left) / cores, max(left))
        where = f"on {cores} core{'s' if cores != 1 else ''}"
    else:
        wall, where = sum(left), "on one core"
    jobs_left = f"{len(left)} job{'s' if len(left) != 1 else ''}"
    return (f"{head}; about {duration(wall)} left for this run's {jobs_left} {where}"
            f" ({'; '.join(words)})")


def update(progress: PathLike, now: float | None = None,
           note: str | None = None) -> str | None:
    """Rewrite the progress line from the plan, the outputs on disk and the times file, with
    ``note`` at its end (e.g. that the run stopped).

    Returns
    -------
    str or None
        The line written; None (nothing written) without a plan of the current version.
    """
    try:
        with open(plan_path(progress)) as handle:
            plan = json.load(handle)
    except (OSError, ValueError):
        return None
    if plan.get("version") != PLAN_VERSION:
        return None
    started = plan["started"]
    done = [outputs_done(job["outputs"], started if job["scheduled"] else None)
            for job in plan["jobs"]]
    line = progress_line(plan, done, read_times(times_path(progress)), now, note)
    _atomic_write(progress, line + "\n")
    return line
