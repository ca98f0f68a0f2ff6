"""Resumed shear runs repeat the uninterrupted ones, with near-field drag or the implicit
integrator, on 1 and 2 ranks.

Each run is a real ``python -m analysis.launcher shear`` job (real LAMMPS with the plugin):
the piecewise law at phi = 0.80, eta_s gdot/E* = 1e-3, with the near-field drag of EHD
lubrication or of mu = 0.1 friction, whose force uses the velocities of the step before. A
killed run and its resumption must give the uninterrupted run's stress series: the
near-field drag of the first step after the resume is that of the previous step's
velocities, kept in the restart file (fix spg/overdamped's restart state). Before that
state was kept the resumed series differed by 4e-6 (EHD) and 2e-3 (mu) of the largest
stress; the tolerance is 1e-12 of it, over the half strain unit after the resume. The
implicit integrator (no near-field drag) starts each linear solve from the velocities of the
step before, which the restart file holds too.

Damaged checkpoints (the newest truncated, every one emptied) are passed over before LAMMPS
starts: the run resumes from the one before, or starts afresh, says so in its log, and
still gives the uninterrupted series.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis.checkpoint import MANIFEST
from analysis.io import read_timeseries
from analysis.lammps_plugin import open_lammps, repo_root

pytestmark = pytest.mark.slow

INPUTS = repo_root() / "lammps_inputs"
STRESSES = ["sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
NEARFIELD = {"ehd": "ehd yes", "mu": "mu 0.1", "implicit": ""}
#: The implicit runs' step, G dt / eta_s = 5 with this G (E*): dt = 10, about twice the
#: stability bound of forward Euler in this packing, capped by a strain per step of 1e-2.
IMPLICIT = ["--var", "integrator", "implicit", "--var", "dt_factor", "5",
            "--var", "modulus", "0.5", "--var", "strain_step_max", "1e-2"]
EULER = ["--var", "integrator", "euler", "--var", "dt_factor", "0.5", "--var", "modulus", "0",
         "--var", "strain_step_max", "2e-5"]
CHUNK = 0.1  # strain between checkpoints
STRAIN_MAX = 0.8
RTOL = 1e-12  # of the largest stress of the run


def command(datafile: Path, outdir: Path, nearfield: str, ranks: int) -> list[str]:
    """The launcher command of one shear run; the stop rule cannot stop it before STRAIN_MAX."""
    mpi = ["--mpi", f"mpirun -n {ranks}"] if ranks > 1 else []
    return [
        sys.executable, "-m", "analysis.launcher", *mpi, "--log", str(outdir / "lammps.log"),
        "--describe", f"shear test {outdir.name}", "shear",
        "--input", str(INPUTS / "in.shear"), "--outdir", str(outdir),
        "--start", str(datafile), "--h5", str(outdir / "stress.h5"),
        "--chunk-strain", str(CHUNK), "--precision", "1e-9", "--strain-max", str(STRAIN_MAX),
        "--var", "data_in", str(datafile), "--var", "law", "piecewise",
        "--var", "nearfield", NEARFIELD[nearfield], "--var", "ghost_velocity", "yes",
        "--var", "rate", "1e-3", "--var", "strain_sample", "0.002",
        "--var", "strain_restart", str(CHUNK), *(IMPLICIT if nearfield == "implicit" else EULER),
        "--var", "fphi", "0.01", "--var", "outdir", str(outdir),
    ]


def run(args: list[str]) -> subprocess.CompletedProcess:
    result = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return result


def interrupt(args: list[str], outdir: Path, checkpoints: int) -> None:
    """Start a run and stop it with SIGTERM, as a scheduler does, once it has written
    ``checkpoints`` checkpoints."""
    outdir.mkdir(parents=True)
    launcher = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while len(_manifest(outdir)) < checkpoints and time.monotonic() < deadline:
        assert launcher.poll() is None, launcher.communicate()
        time.sleep(0.02)
    launcher.send_signal(signal.SIGTERM)
    _, stderr = launcher.communicate(timeout=60)
    assert launcher.returncode != 0, "the run ended before it could be interrupted"
    assert "failed" in stderr
    assert len(_manifest(outdir)) >= checkpoints and not (outdir / "stress.h5").exists()


def _manifest(outdir: Path) -> list[dict]:
    try:
        return json.loads((outdir / MANIFEST).read_text())["checkpoints"]
    except (OSError, ValueError):
        return []


def assert_same_series(resumed: Path, straight: Path, from_strain: float = 0.0) -> None:
    a = read_timeseries(resumed / "stress.h5")[0]
    b = read_timeseries(straight / "stress.h5")[0]
    np.testing.assert_array_equal(a["TimeStep"], b["TimeStep"])
    after = (b["strain"] >= from_strain).to_numpy()
    assert b["strain"][after].max() - from_strain >= 0.5  # the half strain unit after it
    scale = np.abs(b[STRESSES].to_numpy()).max()
    difference = np.abs(a[STRESSES].to_numpy()[after] - b[STRESSES].to_numpy()[after]).max()
    assert difference <= RTOL * scale, f"resumed run off by {difference / scale:.2e}"


@pytest.fixture(scope="module")
def start(packing) -> Path:
    # a tiny initial tilt makes the box triclinic, as the campaign's packings are
    return packing(100, phi=0.80, seed=5, tilts=(1e-6, 0.0, 0.0)).datafile


@pytest.fixture(scope="module")
def straight(start, tmp_path_factory):
    """The uninterrupted runs, one per (near-field model, ranks)."""
    folder = tmp_path_factory.mktemp("straight")
    done: dict[tuple[str, int], Path] = {}

    def get(nearfield: str, ranks: int) -> Path:
        if (nearfield, ranks) not in done:
            outdir = folder / f"{nearfield}_{ranks}"
            outdir.mkdir()
            run(command(start, outdir, nearfield, ranks))
            done[nearfield, ranks] = outdir
        return done[nearfield, ranks]

    return get


@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("nearfield", ["ehd", "mu", "implicit"])
def test_resumed_shear_run_repeats_the_uninterrupted_one(start, straight, tmp_path,
                                                             nearfield, ranks):
    outdir = tmp_path / "run"
    args = command(start, outdir, nearfield, ranks)
    interrupt(args, outdir, checkpoints=1)
    resumed_at = _manifest(outdir)[-1]["step"]
    run(args)
    log = (outdir / "lammps.log").read_text()
    assert f"resumed from the checkpoint at step {resumed_at}" in log
    reference = straight(nearfield, ranks)
    h5 = read_timeseries(reference / "stress.h5")
    strain = float(h5[0].loc[h5[0]["TimeStep"] <= resumed_at, "strain"].max())
    assert_same_series(outdir, reference, from_strain=strain)
    assert not list(outdir.glob("restart.*")) and not (outdir / MANIFEST).exists()


def test_truncated_checkpoint_falls_back_to_the_one_before(start, straight, tmp_path):
    outdir = tmp_path / "run"
    args = command(start, outdir, "ehd", 1)
    interrupt(args, outdir, checkpoints=2)
    before, newest = _manifest(outdir)[-2:]
    path = outdir / newest["restart"]
    path.write_bytes(path.read_bytes()[: newest["size"] // 2])
    run(args)
    log = (outdir / "lammps.log").read_text()
    assert (f"checkpoint {newest['restart']} (step {newest['step']}) is damaged: "
            f"{newest['size'] // 2} bytes where {newest['size']} were written") in log
    assert f"resuming from the checkpoint at step {before['step']}" in log
    assert f"resumed from the checkpoint at step {before['step']}" in log
    assert_same_series(outdir, straight("ehd", 1))


def test_empty_checkpoints_start_the_run_afresh(start, straight, tmp_path):
    outdir = tmp_path / "run"
    args = command(start, outdir, "ehd", 1)
    interrupt(args, outdir, checkpoints=2)
    for entry in _manifest(outdir):
        (outdir / entry["restart"]).write_bytes(b"")
    run(args)
    log = (outdir / "lammps.log").read_text()
    assert log.count("is damaged: 0 bytes where") == 2
    assert "starting afresh" in log and "resumed from the checkpoint" not in log
    assert_same_series(outdir, straight("ehd", 1))


def test_checkpoints_of_another_run_are_not_resumed(start, straight, tmp_path):
    """A checkpoint whose signature is another run's (here: another rate) is replaced."""
    outdir = tmp_path / "run"
    other = command(start, outdir, "ehd", 1)
    other[other.index("rate") + 1] = "2e-3"
    interrupt(other, outdir, checkpoints=1)
    run(command(start, outdir, "ehd", 1))
    assert "resum" not in (outdir / "lammps.log").read_text()
    assert_same_series(outdir, straight("ehd", 1))


SET_UP = """
pair_style spg piecewise mu 0.1
pair_coeff * *
comm_modify vel yes
neighbor 0.3 bin
fix shear all deform 1 xy erate 1e-3 remap v flip yes
fix move all spg/overdamped shear yes fphi 0.01
"""


def _velocities(lmp) -> np.ndarray:
    return np.array(lmp.gather_atoms("v", 1, 3)).reshape(-1, 3)


def test_restart_keeps_the_velocities_of_the_last_step(start, tmp_path):
    """fix spg/overdamped defined after read_restart starts from the restart's velocities,
    those of the last step, as the near-field drag of the next step needs (a fresh fix would
    take the affine flow's): its first forces are the continued run's."""
    restart = tmp_path / "state.restart"
    lmp = open_lammps()
    try:
        lmp.commands_string(f"units lj\natom_style sphere\nread_data {start}\n{SET_UP}")
        lmp.commands_string(f"timestep 0.5\nrun 400\nwrite_restart {restart}\nrun 0")
        continued = _velocities(lmp)
    finally:
        lmp.close()
    lmp = open_lammps()
    try:
        lmp.commands_string(f"read_restart {restart}\n{SET_UP}\nrun 0")
        resumed = _velocities(lmp)
    finally:
        lmp.close()
    flow = np.abs(continued).max()
    assert np.abs(resumed - continued).max() <= 1e-10 * flow
