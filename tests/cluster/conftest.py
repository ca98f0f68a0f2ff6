"""Fixtures of the cluster tests: a local reference run, and a SLURM cluster on localhost."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from cluster_runner import CONFIG, snakemake, table_targets
from slurm_cluster import SlurmCluster, install


@pytest.fixture(scope="session")
def reference(tmp_path_factory) -> Path:
    """Working directory of a local, uninterrupted, one-rank run of the cluster campaign."""
    workdir = tmp_path_factory.mktemp("reference")
    result = snakemake(
        *table_targets("cluster"), "--cores", "2", "--configfile", str(CONFIG), cwd=workdir,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-5000:]
    return workdir


@pytest.fixture(scope="session")
def slurm() -> Iterator[SlurmCluster]:
    """A running single-node SLURM cluster; every daemon stopped afterwards."""
    install()
    cluster = SlurmCluster().start()
    try:
        yield cluster
    finally:
        cluster.stop()
