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
step before, which the restart file holds too; the adaptive one, whose launcher ends each
chunk on a sample, also needs the step it proposes next (the fix's restart state), and its
steps vary before the first checkpoint.

Damaged checkpoints (the newest truncated, every one emptied) are passed over before LAMMPS
starts: the run resumes from the one before, or starts afresh, says so in its log, and
still gives the uninterrupted series. So is a restart file cut short before it was recorded
(LAMMPS ignores the failure of the fclose that writes its end), whose manifest entry, taken of
the cut file, looks whole: the file lacks the magic string LAMMPS writes at its end, which
checkpoint.record() now refuses to register.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis import checkpoint
from analysis.checkpoint import MANIFEST, IncompleteRestartError
from analysis.io import read_timeseries
from analysis.lammps_plugin import open_lammps, repo_root

pytestmark = pytest.mark.slow

INPUTS = repo_root() / "lammps_inputs"
STRESSES = ["sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
NEARFIELD = {"ehd": "ehd yes", "mu": "mu 0.1", "implicit": "", "adaptive": ""}
#: The implicit runs' step, dt = 10 (G dt / eta_s = 5 with G = 0.5 E*, and a strain per step
#: of 1e-2 at this rate), about twice the stability bound of forward Euler in this packing.
IMPLICIT = ["--var", "integrator", "implicit", "--var", "dt_factor", "5",
            "--var", "dt", "10.0", "--var", "strain_step_max", "1e-2"]
#: The adaptive step from the same first step; its step size changes before the first
#: checkpoint, and the step it proposes next is restart state.
ADAPTIVE = ["--var", "integrator", "adaptive", "--var", "dt_factor", "5",
            "--var", "dt", "10.0", "--var", "strain_step_max", "1e-2",
            "--var", "adapt_tol", "1e-3"]
EULER = ["--var", "integrator", "euler", "--var", "dt_factor", "0.5", "--var", "dt", "0",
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
        "--var", "strain_restart", str(CHUNK),
        *{"implicit": IMPLICIT, "adaptive": ADAPTIVE}.get(nearfield, EULER),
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
@pytest.mark.parametrize("nearfield", ["ehd", "mu", "implicit", "adaptive"])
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
    if nearfield == "adaptive":  # its checkpoints are on a sample
        assert f"at step {resumed_at} (strain {strain:.4f})" in log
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


def _cut(path: Path, size: int) -> dict:
    """Cut ``path`` to ``size`` bytes; the manifest entry a record() of the cut file made."""
    path.write_bytes(path.read_bytes()[:size])
    return {"size": size, "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


@pytest.mark.parametrize("cut", ["newest", "both"])
def test_restart_cut_short_with_a_whole_looking_manifest_is_passed_over(start, straight,
                                                                          tmp_path, cut):
    """A restart file cut short before record() took its size and hash (a full disk: the
    manifest matches the cut file) lacks LAMMPS's end-of-file magic string: passed over, the
    run resumes from the checkpoint before it, or starts afresh, and says so."""
    outdir = tmp_path / "run"
    args = command(start, outdir, "ehd", 1)
    interrupt(args, outdir, checkpoints=2)
    manifest = json.loads((outdir / MANIFEST).read_text())
    entries = manifest["checkpoints"][-1:] if cut == "newest" else manifest["checkpoints"]
    for entry in entries:
        entry.update(_cut(outdir / entry["restart"], entry["size"] - 1000))
    (outdir / MANIFEST).write_text(json.dumps(manifest))
    run(args)
    log = (outdir / "lammps.log").read_text()
    for entry in entries:
        assert (f"checkpoint {entry['restart']} (step {entry['step']}) is damaged: incomplete"
                in log)
    assert "Incomplete or corrupted LAMMPS restart file" not in log
    if cut == "newest":
        before = manifest["checkpoints"][-2]["step"]
        assert f"resuming from the checkpoint at step {before}" in log
        assert f"resumed from the checkpoint at step {before}" in log
    else:
        assert "starting afresh" in log and "resumed from the checkpoint" not in log
    assert_same_series(outdir, straight("ehd", 1))


def _write_restart(datafile: Path, path: Path) -> Path:
    """A real LAMMPS restart file of the packing ``datafile``."""
    lmp = open_lammps()
    try:
        lmp.commands_string(f"units lj\natom_style sphere\nread_data {datafile}\n"
                            f"pair_style spg piecewise\npair_coeff * *\nwrite_restart {path}")
    finally:
        lmp.close()
    return path


def _lammps_reads(path: Path) -> bool:
    lmp = open_lammps()
    try:
        lmp.command(f"read_restart {path}")
        return True
    except Exception as error:  # LAMMPS raises Exception with its ERROR message
        # "Incomplete or corrupted LAMMPS restart file" (ReadRestart::check_eof_magic), or for
        # a file cut to its first magic string an earlier complaint about the file
        assert "restart file" in str(error).lower(), error
        return False
    finally:
        lmp.close()


@pytest.mark.parametrize("missing", [1, 16, 17, 1000, "all but 16"])
def test_record_refuses_a_restart_file_cut_short(start, tmp_path, missing):
    """record() of a restart file whose end LAMMPS did not write raises, naming the file, and
    leaves the manifest (and the checkpoint it names) as they were; LAMMPS's read_restart
    refuses the same file."""
    outdir = tmp_path / "run"
    outdir.mkdir()
    first = checkpoint.record(outdir, "run", _write_restart(start, outdir / "restart.tmp"), 100,
                              None)
    assert checkpoint.restart_fault(outdir / first.restart) is None
    assert _lammps_reads(outdir / first.restart)
    manifest = (outdir / MANIFEST).read_bytes()
    written = _write_restart(start, outdir / "restart.tmp")
    whole = written.stat().st_size
    size = 16 if missing == "all but 16" else whole - missing
    _cut(written, size)
    copy = tmp_path / "cut.lmp"
    copy.write_bytes(written.read_bytes())
    with pytest.raises(IncompleteRestartError, match="restart.tmp") as raised:
        checkpoint.record(outdir, "run", written, 200, first)
    assert str(outdir / "restart.tmp") in str(raised.value) and "step 200" in str(raised.value)
    assert not written.exists()  # deleted: a full disk needs the space
    assert (outdir / MANIFEST).read_bytes() == manifest
    assert sorted(p.name for p in outdir.iterdir()) == [MANIFEST, first.restart]
    assert checkpoint.usable(outdir, "run") == (None, ["the samples of the checkpoints "
                                                      "(samples.txt) are missing"])
    (outdir / checkpoint.SAMPLES).write_text("# TimeStep\n100\n")
    assert checkpoint.usable(outdir, "run") == (first, [])
    assert not _lammps_reads(copy)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
def test_remove_syncs_the_outputs_before_the_checkpoint_goes(start, tmp_path, monkeypatch):
    """A finished run's final.data (written by LAMMPS, not synced by it) and HDF5 series are
    on disk, and the folder too, before the first checkpoint file is deleted."""
    outdir = tmp_path / "run"
    outdir.mkdir()
    checkpoint.record(outdir, "run", _write_restart(start, outdir / "restart.tmp"), 100, None)
    (outdir / checkpoint.SAMPLES).write_text("# TimeStep\n100\n")
    (outdir / "final.data").write_text("LAMMPS data file\n")
    (outdir / "stress.h5").write_bytes(b"\x89HDF")
    events: list[tuple[str, str]] = []
    fsync, unlink = os.fsync, Path.unlink

    def traced_fsync(fd: int) -> None:
        events.append(("fsync", os.path.realpath(f"/proc/self/fd/{fd}")))
        fsync(fd)

    def traced_unlink(path: Path, missing_ok: bool = False) -> None:
        events.append(("unlink", os.path.realpath(path)))
        unlink(path, missing_ok=missing_ok)

    monkeypatch.setattr(os, "fsync", traced_fsync)
    monkeypatch.setattr(Path, "unlink", traced_unlink)
    checkpoint.remove(outdir)
    first_unlink = next(i for i, e in enumerate(events) if e[0] == "unlink")
    synced = {path for kind, path in events[:first_unlink] if kind == "fsync"}
    assert {os.path.realpath(outdir / name) for name in ("final.data", "stress.h5")} <= synced
    assert os.path.realpath(outdir) in synced
    assert sorted(p.name for p in outdir.iterdir()) == ["final.data", "stress.h5"]


@pytest.mark.parametrize("differs", ["rate", "code"])
def test_checkpoints_of_another_run_are_not_resumed(start, straight, tmp_path, differs):
    """A checkpoint whose signature is another run's (another rate, or the same run of other
    code: another input script or plugin, analysis/codehash.py) is replaced."""
    outdir = tmp_path / "run"
    other = command(start, outdir, "ehd", 1)
    if differs == "rate":
        other[other.index("rate") + 1] = "2e-3"
    else:
        other += ["--code-hash", "0123456789abcdef"]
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


#: A job whose stop rule is met once its samples reach strain 0.3 (a chunk boundary), as if by
#: precision: the same for the uninterrupted, the killed and the resumed run, so that the test
#: is about where a resumed run stops, not about the estimator. With argument "kill", it stands
#: in for a job killed while it finished: after its last checkpoint and its end state, before
#: its HDF5 series and the checkpoint's removal.
STOPPING_JOB = """
import os, sys
from dataclasses import replace
from analysis import jobs
rule = jobs._rule
def stop_at(args, strain, stress, at_end):
    verdict = rule(args, strain, stress, at_end)
    if strain[-1] >= 0.3 - 1e-9:
        verdict = replace(verdict, stop=True, reason="precision")
    return verdict
jobs._rule = stop_at
if sys.argv[1] == "kill":
    jobs._write_h5 = lambda *args, **kwargs: os._exit(137)
sys.exit(jobs.main(sys.argv[2:]))
"""


def test_a_run_killed_while_it_finished_stops_where_it_did(start, tmp_path):
    """A run that met its stop rule at a checkpoint and was killed before its HDF5 series
    was written judges its checkpoint's samples before it runs on: it ends where the
    uninterrupted run ended, not one chunk later."""
    def job(outdir: Path, mode: str) -> int:
        args = command(start, outdir, "ehd", 1)
        with open(outdir / "lammps.log", "a") as log:
            return subprocess.run(
                [sys.executable, "-c", STOPPING_JOB, mode, *args[args.index("shear"):]],
                stdout=log, stderr=subprocess.STDOUT, timeout=600).returncode

    straight, killed = tmp_path / "straight", tmp_path / "killed"
    for outdir in (straight, killed):
        outdir.mkdir()
    assert job(straight, "run") == 0
    frame, attrs = read_timeseries(straight / "stress.h5")
    assert attrs["stop_reason"] == "precision"
    assert frame["strain"].iloc[-1] < STRAIN_MAX - 0.2
    assert job(killed, "kill") == 137
    assert (killed / MANIFEST).exists() and not (killed / "stress.h5").exists()
    assert job(killed, "run") == 0
    assert "resumed from the checkpoint" in (killed / "lammps.log").read_text()
    resumed, _ = read_timeseries(killed / "stress.h5")
    np.testing.assert_array_equal(resumed["TimeStep"], frame["TimeStep"])
