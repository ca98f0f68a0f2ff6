"""The one launcher of every LAMMPS job: ``python -m analysis.launcher [--mpi CMD] --log FILE
JOB ...``.

It runs ``CMD python -m analysis.jobs JOB ...`` (``CMD`` e.g. ``mpirun -n 4``; empty for one
process) with its output in ``FILE`` and, when the job fails, prints one line to standard error
and exits with status 1::

    <describe> failed (exit status N): <reason>

The reason is the job's own failure line or LAMMPS's first ERROR line; a job that left neither
was killed from outside (a signal, a scheduler's time limit, the out-of-memory killer), and the
line says so with the last line of its log. A SIGTERM or SIGINT sent to the launcher (a
scheduler ending the job) is passed on to the job. This module imports nothing heavy, so that
supervising a job costs no more than a Python start.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
import sys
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.launcher",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--mpi", default="",
                        help="MPI launcher and its options, e.g. 'mpirun -n 4'")
    parser.add_argument("--log", required=True, type=Path, help="the job's log")
    parser.add_argument("--describe", default="LAMMPS job", help="the job, for messages")
    args, job = parser.parse_known_args(argv)
    command = [*shlex.split(args.mpi), sys.executable, "-m", "analysis.jobs", *job,
               "--describe", args.describe]
    # this Python's folder first: a bare `mpirun` is then the one of the MPI LAMMPS was built with
    env = {**os.environ, "PATH": os.pathsep.join([str(Path(sys.executable).parent),
                                                   os.environ.get("PATH", "")])}
    args.log.parent.mkdir(parents=True, exist_ok=True)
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
    if status == 0:
        return 0
    shown = status if status > 0 else 128 - status  # killed by signal -status, as a shell says
    reason = failure_reason(args.log, args.describe)
    print(f"{args.describe} failed (exit status {shown}): {reason}", file=sys.stderr, flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())
