"""MPI: the shear rule on 2 ranks (profile resources tasks/mpi) repeats 1 rank to round-off.

Rerun the high-rate shear run of the reference campaign (2000 steps) with
`--set-resources shear:tasks=2`: the domain is split in two, forces across the cut are
summed in another order, and the stresses may differ in the last digits only.
Measured: 1.3e-13 of the largest stress; the test allows 1e-9.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from cluster_runner import CONFIG, copy_workdir, log_of, run_dir, snakemake

from analysis.io import read_timeseries

pytestmark = [pytest.mark.workflow, pytest.mark.slow]

STRESSES = ["sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
RTOL = 1e-9


def test_two_ranks_repeat_one_rank(reference: Path, tmp_path: Path):
    workdir = copy_workdir(reference, tmp_path / "campaign")
    high = run_dir(workdir, "cluster", "0.1")
    target = str((high / "stress.h5").relative_to(workdir))
    result = snakemake(
        target,
        "--cores", "2", "--configfile", str(CONFIG), "--forcerun", "shear",
        "--set-threads", "shear=2", "--set-resources", "shear:tasks=2", "shear:mpi=mpirun",
        cwd=workdir,
    )
    assert result.returncode == 0, result.stdout[-4000:]
    log = log_of(high).read_text()
    assert "with 2 MPI tasks" in log
    two, _ = read_timeseries(high / "stress.h5")
    one, _ = read_timeseries(run_dir(reference, "cluster", "0.1") / "stress.h5")
    np.testing.assert_array_equal(two["TimeStep"], one["TimeStep"])
    scale = np.abs(one[STRESSES].to_numpy()).max()
    np.testing.assert_allclose(
        two[STRESSES].to_numpy(), one[STRESSES].to_numpy(), rtol=0, atol=RTOL * scale
    )
    np.testing.assert_allclose(two["energy"], one["energy"], rtol=RTOL)
