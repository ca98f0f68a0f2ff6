"""Snakemake and LAMMPS processes of the cluster tests: start, watch, kill.

Snakemake ignores SIGTERM while it waits for jobs, so every run here is in a session of
its own and a timeout kills that whole process group with SIGKILL.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import yaml

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
SNAKEMAKE = str(BIN / "snakemake")
CONFIG = HERE / "config_cluster.yaml"
TABLES = [
    "statics", "quasistatic", "quasistatic_mean", "flow", "flow_mean", "fits_statics",
    "fits_hb", "fits_master",
]


def load_config(path: Path = CONFIG) -> dict:
    with open(path) as handle:
        return yaml.safe_load(handle)


def write_config(path: Path, config: dict) -> Path:
    with open(path, "w") as handle:
        yaml.safe_dump(config, handle)
    return path


def table_targets(campaign: str) -> list[str]:
    return [f"results/{campaign}/tables/{name}.csv" for name in TABLES]


def _command(args: tuple[str, ...], cwd: Path, snakefile: Path) -> list[str]:
    return [SNAKEMAKE, "--snakefile", str(snakefile), "--directory", str(cwd), *args]


def _env(extra: dict[str, str] | None) -> dict[str, str]:
    env = {**os.environ, **(extra or {})}
    env["PATH"] = f"{BIN}{os.pathsep}{env['PATH']}"
    return env


def snakemake(
    *args: str,
    cwd: Path,
    timeout: float = 300.0,
    env: dict[str, str] | None = None,
    snakefile: Path = REPO / "Snakefile",
) -> subprocess.CompletedProcess[str]:
    """Run snakemake to the end; on timeout kill its process group and fail."""
    proc = subprocess.Popen(
        _command(args, cwd, snakefile),
        cwd=cwd,
        env=_env(env),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_group(proc)
        out, _ = proc.communicate()
        raise AssertionError(
            f"snakemake ran past {timeout} s and was killed:\n{out[-5000:]}"
        ) from None
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, "")


def start_snakemake(
    *args: str, cwd: Path, log: Path, env: dict[str, str] | None = None
) -> subprocess.Popen:
    """Start snakemake in its own session, its output into ``log``."""
    with open(log, "w") as handle:
        return subprocess.Popen(
            _command(args, cwd, REPO / "Snakefile"),
            cwd=cwd,
            env=_env(env),
            stdout=handle,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the process group of ``proc`` (snakemake and all it started)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def wait_for(predicate: Callable[[], object], timeout: float, what: str) -> object:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def lammps_pids(workdir: Path) -> list[int]:
    """The LAMMPS processes (``python -m analysis.jobs``, every rank) working in ``workdir``."""
    pids = []
    workdir = workdir.resolve()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            argv = (proc / "cmdline").read_bytes().split(b"\0")
            cwd = (proc / "cwd").resolve()
        except OSError:
            continue
        if b"analysis.jobs" in argv and cwd == workdir:
            pids.append(int(proc.name))
    return pids


def signal_all(pids: list[int], signum: int) -> None:
    for pid in pids:
        try:
            os.kill(pid, signum)
        except ProcessLookupError:
            pass


def sigkill(pids: list[int]) -> None:
    signal_all(pids, signal.SIGKILL)


def read_tables(workdir: Path, campaign: str) -> dict[str, pd.DataFrame]:
    tables = workdir / "results" / campaign / "tables"
    return {name: pd.read_csv(tables / f"{name}.csv") for name in TABLES}


def run_dir(workdir: Path, campaign: str, rate: str, law="power1.5", phi="0.85") -> Path:
    return (
        workdir / "results" / campaign / "shear" / f"law~{law}" / "nearfield~none"
        / f"phi~{phi}" / f"rate_G~{rate}" / "seed~1"
    )


def log_of(run: Path) -> Path:
    """The LAMMPS log of a run folder (logs/ mirrors results/)."""
    parts = list(run.parts)
    parts[parts.index("results")] = "logs"
    return Path(*parts) / "lammps.log"


def copy_workdir(source: Path, target: Path) -> Path:
    """A copy of a working directory that keeps every modification time."""
    shutil.copytree(source, target, symlinks=True)
    return target
