"""Run the real Snakemake on the project's Snakefile in a scratch directory."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
TINY = REPO / "tests" / "workflow" / "config_tiny.yaml"


#: What a copy of the project needs to run the workflow: the Snakefile and what it reads (the
#: analysis package and the built plugin are the installed ones).
PROJECT_PARTS = ("Snakefile", "workflow", "lammps_inputs", "plugin", "config", "profiles")


def copy_project(destination: Path) -> Path:
    """A copy of the project's workflow, input scripts and plugin sources in ``destination``,
    for tests that edit them; returns its Snakefile."""
    destination.mkdir(parents=True, exist_ok=True)
    for part in PROJECT_PARTS:
        source = REPO / part
        if source.is_dir():
            shutil.copytree(source, destination / part,
                            ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, destination / part)
    return destination / "Snakefile"


def snakemake(*args: str, cwd: Path, timeout: float = 120.0,
              snakefile: Path = REPO / "Snakefile") -> subprocess.CompletedProcess[str]:
    """Run snakemake on ``snakefile`` (the repository's) with ``cwd`` as working directory.

    The command is killed (not only terminated) at the timeout: Snakemake ignores
    SIGTERM while it waits for jobs.
    """
    return subprocess.run(_command(args, cwd, snakefile), cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env=_env())


def start_snakemake(*args: str, cwd: Path, stdout,
                    snakefile: Path = REPO / "Snakefile") -> subprocess.Popen:
    """Start snakemake as :func:`snakemake` does, without waiting; output to ``stdout``. It
    leads a process group of its own, so that a test can kill it with all its jobs."""
    return subprocess.Popen(_command(args, cwd, snakefile), cwd=cwd, stdout=stdout,
                            stderr=subprocess.STDOUT, text=True, env=_env(),
                            start_new_session=True)


def _command(args: tuple[str, ...], cwd: Path, snakefile: Path) -> list[str]:
    return [SNAKEMAKE, "--snakefile", str(snakefile), "--directory", str(cwd), *args]


def _env() -> dict[str, str]:
    """This Python's folder first on PATH (its snakemake, lmp and mpirun)."""
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}


def load_config(path: Path) -> dict:
    with open(path) as handle:
        return yaml.safe_load(handle)


def write_config(path: Path, config: dict) -> Path:
    with open(path, "w") as handle:
        yaml.safe_dump(config, handle)
    return path
