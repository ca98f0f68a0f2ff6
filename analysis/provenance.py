"""What made an output: the run's parameters, the config and the software versions."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from analysis.lammps_plugin import repo_root

PACKAGES = (
    "lammps",
    "mpich",
    "numpy",
    "scipy",
    "pandas",
    "h5py",
    "snakemake",
    "spheropack",
    "freud-analysis",
    "spg-flow",
)


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU model name (Linux's ``cpuinfo``), else platform's processor or machine type:
    the machine a benchmark's timings come from."""
    try:
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def software_versions() -> dict[str, str]:
    """Versions of the packages that produce the results, and the git commit of the project."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    try:
        versions["git_commit"] = subprocess.run(
            ["git", "-C", str(repo_root()), "describe", "--always", "--dirty", "--abbrev=12"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        versions["git_commit"] = "unknown"
    return versions


def run_attributes(
    run: dict[str, Any], rate_estar: float, config: dict[str, Any]
) -> dict[str, Any]:
    """File attributes of a shear run's HDF5 time series.

    Parameters
    ----------
    run
        The run's wildcards as values: law, nearfield, phi, rate (in ``rate_units``), seed, ...
    rate_estar
        The applied rate eta_s*gdot/E*.
    config
        The campaign's whole config, stored as JSON.
    """
    return {
        **run,
        "rate_Estar": rate_estar,
        "config": config,
        "versions": software_versions(),
    }
