"""Quasi-static shear through the launcher: flips, relaxation methods, resume, failures.

Each run is a real ``python -m analysis.launcher quasistatic`` job (real LAMMPS with the
plugin) on a small relaxed Hertz packing.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from spg_lammps import start

from analysis.geometry import minimum_image
from analysis.io import read_lammps_data, read_timeseries
from analysis.lammps_plugin import open_lammps, repo_root

pytestmark = pytest.mark.slow

INPUTS = repo_root() / "lammps_inputs"
STRESSES = ["sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]


def launch(datafile: Path, outdir: Path, *, relax: str = "fire", dgamma: float = 2e-3,
           ftol_rel: float = 1e-4, strain_max: float = 0.2, chunk: float = 0.05,
           wait: bool = True, extra: list[str] | None = None,
           ) -> subprocess.CompletedProcess | subprocess.Popen:
    """Run (or start) one quasi-static job; the stop rule cannot stop it before strain_max."""
    command = [
        sys.executable, "-m", "analysis.launcher", "--log", str(outdir / "lammps.log"),
        "--describe", f"quasi-static test {outdir.name}", "quasistatic",
        "--input", str(INPUTS / "in.quasistatic"), "--outdir", str(outdir),
        "--start", str(datafile), "--h5", str(outdir / "stress.h5"),
        "--attrs", '{"law": "power1.5", "phi": 0.85, "seed": 1, "n_particles": 64}',
        "--chunk-strain", str(chunk), "--precision", "1e-9", "--strain-steady-min", "0",
        "--strain-max", str(strain_max),
        "--var", "data_in", str(datafile), "--var", "law", "power 1.5",
        "--var", "inputs", str(INPUTS), "--var", "dgamma", str(dgamma),
        "--var", "relax", relax, "--var", "ftol_rel", str(ftol_rel),
        "--var", "outdir", str(outdir), *(extra or []),
    ]
    outdir.mkdir(parents=True, exist_ok=True)
    if not wait:
        return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def small(packing) -> Path:
    # a tiny initial tilt makes the box triclinic, as the campaign's packings are
    return packing(64, phi=0.85, seed=3, tilts=(1e-6, 0.0, 0.0)).datafile


def test_flip_changes_nothing_the_relaxation_sees(small):
    """Quasi-static steps across xy = lx/2, relaxed after each, with the launcher's flip (xy
    -> xy - lx, no remap) and without it (LAMMPS only warns): the same stresses and energies,
    so the stress series is continuous across a flip."""
    runs = {}
    for flip in (False, True):
        lmp = open_lammps()
        try:
            start(lmp, small)
            lmp.command("change_box all xy final $(0.497*lx) remap")
            lmp.command("min_style cg")
            lmp.command("minimize 0 1e-10 100000 1000000")
            values = []
            for _ in range(4):
                lmp.command("change_box all xy delta $(0.002*ly) remap")
                lo, hi, xy = lmp.extract_box()[:3]
                if flip and xy > 0.5 * (hi[0] - lo[0]):
                    lmp.command("change_box all xy final $(xy-lx)")
                lmp.command("minimize 0 1e-10 100000 1000000")
                values.append([*lmp.extract_compute("press", 0, 1)[:6],
                               lmp.extract_compute("epot", 0, 0)])
            runs[flip] = np.array(values)
            assert not flip or lmp.extract_box()[2] < 0.0  # it did flip
        finally:
            lmp.close()
    stress, energy = np.abs(runs[False][:, :6]).max(), np.abs(runs[False][:, 6]).max()
    assert np.abs(runs[True][:, :6] - runs[False][:, :6]).max() <= 1e-9 * stress
    assert np.abs(runs[True][:, 6] - runs[False][:, 6]).max() <= 1e-12 * energy


def test_launcher_flips_the_tilt(small, tmp_path):
    """Through the flip at strain 0.5 the launcher keeps stepping dgamma, every step relaxed,
    and the end box is inside the flip bounds."""
    result = launch(small, tmp_path / "run", strain_max=0.6, dgamma=5e-3, chunk=0.2)
    assert result.returncode == 0, result.stderr
    frame, attrs = read_timeseries(tmp_path / "run" / "stress.h5")
    np.testing.assert_allclose(np.diff(frame["strain"]), 5e-3, rtol=1e-9)
    assert (frame["fnorm"] <= attrs["ftol"] * (1 + 1e-9)).all()
    final = read_lammps_data(tmp_path / "run" / "final.data")
    lx, xy = final.box[0], final.box[3]
    assert abs(xy) <= 0.5 * lx + 1e-9  # flipped at strain 0.5: the tilt never grows past it
    assert attrs["stop_reason"] == "strain_max"


@pytest.mark.parametrize("relax", ["abcfire", "cg", "overdamped"])
def test_relaxation_methods_agree_on_the_elastic_branch(small, tmp_path, relax):
    """FIRE (the default), ABC-FIRE, CG and steepest descent reach the same equilibria on the
    first elastic branch: the start-up stress curve within 1% of the largest stress."""
    curves = {}
    for method in ("fire", relax):
        result = launch(small, tmp_path / method, relax=method, ftol_rel=1e-6, dgamma=1e-3,
                        strain_max=0.01, chunk=0.01)
        assert result.returncode == 0, result.stderr
        curves[method] = read_timeseries(tmp_path / method / "stress.h5")[0]["sigma_xy"]
    scale = np.abs(curves["fire"]).max()
    np.testing.assert_allclose(curves[relax], curves["fire"], atol=0.01 * scale)
    assert curves["fire"].iloc[-1] > curves["fire"].iloc[0]  # loading: stress grows


@pytest.mark.parametrize("relax", ["fire", "abcfire"])
def test_relaxation_reaches_the_minimum_of_lammps_default_fire(small, tmp_path, relax):
    """From the same start, elastic steps relaxed by today's FIRE (its largest time step 5x
    the first, below the integrator's stability bound) or ABC-FIRE end where FIRE with
    LAMMPS's default (10x, the default to 7f876cb) does: the same energies and positions, to
    what the net-force tolerance leaves (1e-10 of a mean contact force here: positions within
    1e-6 R up to a rigid translation, energies within 1e-9 relative), in fewer iterations."""
    ends = {}
    for name, method, extra in (("lammps", "fire", ["--var", "fire_tmax", "10"]),
                                ("new", relax, None)):
        result = launch(small, tmp_path / name, relax=method, ftol_rel=1e-10, dgamma=1e-3,
                        strain_max=0.002, chunk=0.002, extra=extra)
        assert result.returncode == 0, result.stderr
        frame, _ = read_timeseries(tmp_path / name / "stress.h5")
        assert frame["sigma_xy"].is_monotonic_increasing  # elastic: no stress drop
        ends[name] = (frame, read_lammps_data(tmp_path / name / "final.data"))
    (old, old_end), (new, new_end) = ends["lammps"], ends["new"]
    np.testing.assert_allclose(new["energy"], old["energy"], rtol=1e-9)
    # the shortest image (one run may have wrapped an atom the other did not), less the
    # rigid translation, a zero mode along which the two drift apart by 2e-5 R
    d = minimum_image(new_end.positions - old_end.positions, new_end.box)
    assert np.abs(d - d.mean(axis=0)).max() < 1e-6
    assert new["iterations"].iloc[1:].sum() < old["iterations"].iloc[1:].sum()


@pytest.mark.parametrize("relax", ["fire", "abcfire"])
def test_resumed_run_repeats_the_uninterrupted_one(small, tmp_path, relax):
    """SIGKILL after the first checkpoint, start again: the same series and end state, bit
    for bit (the uninterrupted run, too, continues from each checkpoint re-read)."""
    straight = launch(small, tmp_path / "straight", strain_max=0.3, chunk=0.05, relax=relax)
    assert straight.returncode == 0, straight.stderr
    outdir = tmp_path / "killed"
    proc = launch(small, outdir, strain_max=0.3, chunk=0.05, wait=False, relax=relax)
    deadline = time.monotonic() + 300
    while not (outdir / "checkpoint.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert (outdir / "checkpoint.json").exists(), "no checkpoint within 300 s"
    for pid in _jobs_under(proc.pid):
        os.kill(pid, signal.SIGKILL)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert "quasi-static test killed failed (exit status 137): no ERROR in the log" in stderr
    assert not (outdir / "stress.h5").exists() and any(outdir.glob("restart.*.lmp"))
    resumed = launch(small, outdir, strain_max=0.3, chunk=0.05, relax=relax)
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed from the checkpoint after" in (outdir / "lammps.log").read_text()
    a = read_timeseries(outdir / "stress.h5")[0]
    b = read_timeseries(tmp_path / "straight" / "stress.h5")[0]
    np.testing.assert_array_equal(a["step"], b["step"])
    np.testing.assert_array_equal(a[STRESSES].to_numpy(), b[STRESSES].to_numpy())
    np.testing.assert_array_equal(a["iterations"], b["iterations"])
    ends = [read_lammps_data(d / "final.data") for d in (outdir, tmp_path / "straight")]
    np.testing.assert_array_equal(ends[0].positions, ends[1].positions)


def _jobs_under(parent: int) -> list[int]:
    """The ``python -m analysis.jobs`` children of a launcher."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            argv = (proc / "cmdline").read_bytes().split(b"\0")
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if ppid == parent and b"analysis.jobs" in argv:
            pids.append(int(proc.name))
    return pids


def test_failure_is_one_line_naming_the_run_and_the_cause(tmp_path):
    result = launch(tmp_path / "missing.data", tmp_path / "bad")
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("quasi-static test bad failed (exit status 1): ERROR:")
    assert "missing.data" in lines[0]


def test_bad_stop_rule_fails_before_lammps_starts(small, tmp_path):
    outdir = tmp_path / "rule"
    command = [sys.executable, "-m", "analysis.launcher", "--log", str(outdir / "log"),
               "--describe", "rule test", "quasistatic", "--input",
               str(INPUTS / "in.quasistatic"), "--outdir", str(outdir), "--h5",
               str(outdir / "x.h5"), "--precision", "0", "--strain-max", "1"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert "rule test failed (exit status 1): precision=0.0" in result.stderr
    assert "LAMMPS" not in (outdir / "log").read_text()


def test_a_relaxation_stopped_at_its_iteration_cap_fails_the_run(small, tmp_path):
    """Capped at 5 iterations, the start's relaxation cannot reach its force tolerance: the run
    fails, naming the step, its net force and tolerance, rather than put an unrelaxed stress
    into sigma_y; its last checkpoint is kept."""
    outdir = tmp_path / "capped"
    result = launch(small, outdir, ftol_rel=1e-8, extra=["--var", "relax_iterations", "5"])
    assert result.returncode == 1
    assert re.search(r"the relaxation of quasi-static step 0 \(strain 0\.0000\) stopped at net "
                     r"force \S+ above its tolerance \S+ after 5 iterations \(cap 5\)",
                     result.stderr), result.stderr
    assert not (outdir / "stress.h5").exists()
