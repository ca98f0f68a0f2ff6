"""The one launcher of every LAMMPS job: ``python -m analysis.launcher [--mpi CMD]
[--progress LINE] --log FILE JOB ...``.

It runs ``CMD python -m analysis.jobs JOB ...`` (``CMD`` e.g. ``mpirun -n 4``; empty for one
process) with its output in ``FILE`` and, when the job fails, prints one line to standard error
and exits with status 1::

    <describe> failed (exit status N): <reason>

The reason is the job's own failure line or LAMMPS's first ERROR line; a job that left neither
was killed from outside (a signal, a scheduler's time limit, the out-of-memory killer), and the
line says so with the last line of its log. A SIGTERM or SIGINT sent to the launcher (a
scheduler ending the job) is passed on to the job. With ``--progress``, the campaign's
progress line ``LINE`` (``logs/<campaign>/progress.txt``) is brought up to date when the job
ends, and a successful job's one-core seconds recorded for its estimates
(:mod:`analysis.progress`); a failure to do so is a warning, never the job's failure. This
module imports nothing heavy, so that supervising a job costs no more than a Python start.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path


def failure_reason(log: Path, describe: str) -> str:
    """Why a job failed, from its log: its failure line, LAMMPS's ERROR, or the last line."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        lines = []
    for line in reversed(lines):
        if line.startswith(f"{describe} failed: "):
            return line.removeprefix(f"{describe} failed: ")
    for line in lines:
        if "ERROR" in line:
            return line.strip()
    last = lines[-1].strip() if lines else "(empty log)"
    return ("no ERROR in the log (killed by a signal, a time limit or out of memory?);"
            f" its last line: {last}")


def mpi_ranks(mpi: str) -> int:
    """The rank count of an MPI launcher command (``-n N``, ``-np N``); 1 without one."""
    words = shlex.split(mpi)
    for flag, value in zip(words, words[1:], strict=False):
        if flag in ("-n", "-np") and value.isdigit():
            return int(value)
    return 1


def report_progress(progress: Path, log: Path, seconds: float | None) -> None:
    """Record a job's one-core ``seconds`` (None: it failed) and rewrite the progress line;
    warn on standard error instead of failing."""
    try:
        from analysis import progress as campaign_progress

        if seconds is not None:
            campaign_progress.record(progress, log, seconds)
        campaign_progress.update(progress)
    except Exception as error:  # the job's result matters, not its progress line
        print(f"warning: progress line {progress} not updated: {error}", file=sys.stderr,
              flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.launcher",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--mpi", default="",
                        help="MPI launcher and its options, e.g. 'mpirun -n 4'")
    parser.add_argument("--log", required=True, type=Path, help="the job's log")
    parser.add_argument("--describe", default="LAMMPS job", help="the job, for messages")
    parser.add_argument("--progress", type=Path, default=None,
                        help="the campaign's progress line to update when the job ends")
    args, job = parser.parse_known_args(argv)
    command = [*shlex.split(args.mpi), sys.executable, "-m", "analysis.jobs", *job,
               "--describe", args.describe]
    # this Python's folder first: a bare `mpirun` is then the one of the MPI LAMMPS was built with
    env = {**os.environ, "PATH": os.pathsep.join([str(Path(sys.executable).parent),
                                                   os.environ.get("PATH", "")])}
    args.log.parent.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    with args.log.open("w") as log:
        try:
            process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
        except OSError as error:
            print(f"{args.describe} failed: cannot start {command[0]!r}: {error.strerror}",
                  file=sys.stderr, flush=True)
            return 1

        def forward(signum: int, _frame: object) -> None:
            process.send_signal(signum)

        for signum in (signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, forward)
        status = process.wait()
        wall = time.monotonic() - start
    if args.progress is not None:
        report_progress(args.progress, args.log,
                        wall * mpi_ranks(args.mpi) if status == 0 else None)
    if status == 0:
        return 0
    shown = status if status > 0 else 128 - status  # killed by signal -status, as a shell says
    reason = failure_reason(args.log, args.describe)
    print(f"{args.describe} failed (exit status {shown}): {reason}", file=sys.stderr, flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())
