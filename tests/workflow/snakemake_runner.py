"""Run the real Snakemake on the project's Snakefile in a scratch directory."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
TINY = REPO / "tests" / "workflow" / "config_tiny.yaml"


def snakemake(*args: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run snakemake on the repository's Snakefile with ``cwd`` as working directory.

    The command is killed (not only terminated) at the timeout: Snakemake ignores
    SIGTERM while it waits for jobs.
    """
    return subprocess.run(_command(args, cwd), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=_env())


def start_snakemake(*args: str, cwd: Path, stdout) -> subprocess.Popen:
    """Start snakemake as :func:`snakemake` does, without waiting; output to ``stdout``."""
    return subprocess.Popen(_command(args, cwd), cwd=cwd, stdout=stdout,
                            stderr=subprocess.STDOUT, text=True, env=_env())


def _command(args: tuple[str, ...], cwd: Path) -> list[str]:
    return [SNAKEMAKE, "--snakefile", str(REPO / "Snakefile"), "--directory", str(cwd), *args]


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
