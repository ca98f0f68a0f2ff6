"""fix spg/overdamped integrator implicit: a breakdown of the CG solve stops the run with an error.

The step solves (I + dt M K) u = M f by preconditioned conjugate gradients (P: the 3x3
diagonal blocks of the matrix). The loop ran while |r|^2 > target, which a NaN never is: a
NaN residual ended it as converged and moved the atoms by a NaN velocity, and an indefinite
matrix (which CG cannot solve) went unnoticed. The guard checks, on globally reduced values,
that |M f|, |r|, r^T P^-1 r, alpha and beta are finite and that the curvature p^T A p and
r^T P^-1 r are positive, and names what failed, the time step, the CG iteration and a remedy.

Each test reaches one check with a real run of the plugin; before the guard the solve
detected none of these conditions (the run went on with NaN positions, or stopped steps later
with "Lost atoms"):

- a NaN velocity of one atom (the implicit step's initial guess is the velocity of the step
  before): the residual |r| at CG iteration 0, on one rank and on two (the rank that does not
  hold the atom stops too: the decision is collective);
- a negative time step, -0.6 x forward Euler's bound 2 / (M lambda_max): I + dt M K is
  indefinite while its diagonal blocks, hence P, stay positive definite, so the checks of
  the initial residual pass and the curvature p^T A p inside the loop fails (K is positive
  semi-definite, so at a positive step the matrix is never indefinite: a negative step is
  the only way an input script reaches this check);
- -3 x the bound: the blocks are indefinite too, r^T P^-1 r < 0 at iteration 0;
- a positive step of 1e300: dt M K overflows, and the initial residual with it (|r| = inf:
  the initial guess is the velocity M f the Euler fix that measured the bound left).

A NaN position cannot reach the solve: LAMMPS stops first ("Non-numeric atom coords", at the
remap of the run's set-up). The iteration
cap (1000, no keyword) was already an error ("did not converge"); these packings do not reach
it (at most 162 iterations measured: N = 250, 1e4-1e12 x the bound, tolerance 1e-12). The last
test checks that a normal implicit run, also at a tight tolerance, passes the guards unchanged.
"""

from __future__ import annotations

import re
import subprocess
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import run_lmp, set_positions, set_velocities, start, state
from spg_reference import HERTZ, find_contacts, mobility

from analysis.lammps_plugin import open_lammps

IMPLICIT = "fix flow all spg/overdamped integrator implicit"


@contextmanager
def perturbed_lammps(pack, rng: np.random.Generator):
    """A LAMMPS instance holding ``pack`` (Hertz) with every coordinate moved by Gaussian noise
    of 5% of the mean overlap (zero mean), so that there are forces to relax; yields the
    instance and forward Euler's stability bound 2 / (M lambda_max) there (f_ID of an Euler
    fix with safety 1)."""
    c = find_contacts(pack.x, pack.radius, pack.box)
    noise = rng.normal(0.0, 0.05 * float(np.mean(c.eps * c.rc)), pack.x.shape)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        set_positions(lmp, pack.x + noise - noise.mean(axis=0))
        lmp.commands_string("fix probe all spg/overdamped safety 1\nrun 0 post no")
        bound = float(lmp.extract_fix("probe", 0, 0))
        lmp.command("unfix probe")
        yield lmp, bound
    finally:
        lmp.close()


def breakdown(message: str) -> tuple[int, int, str]:
    """(time step, CG iteration, the failed quantity and verdict) of a CG breakdown error."""
    found = re.search(r"CG breakdown in the implicit step at step (\d+), CG iteration (\d+): "
                      r"(.*?) = \S+ is (not positive|not finite)", message)
    assert found, message
    return int(found[1]), int(found[2]), f"{found[3]} is {found[4]}"


def spectra(lmp, a: float) -> tuple[float, float]:
    """Smallest eigenvalue of I + a K and smallest of its 3x3 diagonal blocks (the
    preconditioner), K the normal contact stiffness assembled in numpy at the present
    positions (``spg_reference``'s Hertz law)."""
    s = state(lmp)
    c = find_contacts(s.x, s.radius, s.box)
    blocks = HERTZ.stiffness(c.eps, c.rc)[:, None, None] * np.einsum(
        "pk,pl->pkl", c.normal, c.normal)
    n = len(s.x)
    k = np.zeros((n, n, 3, 3))
    np.add.at(k, (c.i, c.i), blocks)
    np.add.at(k, (c.j, c.j), blocks)
    np.add.at(k, (c.i, c.j), -blocks)
    np.add.at(k, (c.j, c.i), -blocks)
    diagonal = np.eye(3)[None] + a * k[np.arange(n), np.arange(n)]
    full = np.eye(3 * n) + a * k.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)
    return float(np.linalg.eigvalsh(full).min()), float(np.linalg.eigvalsh(diagonal).min())


def test_nan_velocity_is_a_cg_breakdown_at_the_initial_residual(packing, rng) -> None:
    """A NaN in one atom's velocity between two runs stops the first step of the second run.

    The implicit step starts its CG from the velocity of the step before, so the NaN enters
    the initial residual r = M f - (I + dt M K) u; |r| is NaN at CG iteration 0, at step 3
    (the first of the second run). Before the guard the loop ended there as converged (0
    iterations) and every position near the atom became NaN.
    """
    pack = packing(40, seed=2)
    with perturbed_lammps(pack, rng) as (lmp, bound):
        lmp.commands_string(f"timestep {10.0 * bound!r}\n{IMPLICIT}\nrun 2 post no")
        v = state(lmp).v
        v[3, 0] = np.nan
        set_velocities(lmp, v)
        with pytest.raises(Exception, match="ERROR") as raised:
            lmp.command("run 2 post no")
    message = str(raised.value)
    assert breakdown(message) == (3, 0, "the residual norm |r| is not finite"), message
    assert "NaN or inf in the positions, velocities or forces" in message
    assert "integrator euler" in message and "lower the time step" in message


@pytest.mark.parametrize(("factor", "where", "quantity", "bounds"), [
    (-0.6, "loop", "the curvature p^T (I + dt M K) p is not positive", (-0.1, 0.0)),
    (-3.0, "start", "the preconditioned residual r^T P^-1 r is not positive", (-3.0, -1.0)),
    (None, "start", "the residual norm |r| is not finite", None),
], ids=["indefinite matrix", "indefinite blocks", "overflowing dt"])
def test_bad_time_step_is_a_cg_breakdown(packing, rng, factor, where, quantity,
                                         bounds) -> None:
    """A time step at which the CG cannot solve the step stops the first step with an error.

    ``factor`` x forward Euler's bound (negative: dt M lambda_max = -1.2 and -6), or dt =
    1e300 where it is None. The numpy spectra (``bounds``: the smallest eigenvalue of
    I + dt M K is below the first value, that of its diagonal blocks below the second one, or
    above 0 where the second is 0) show which condition each case is: at -0.6 x the bound
    the matrix is indefinite (smallest eigenvalue measured -0.24) with definite blocks
    (0.12), so the error comes from the curvature inside the loop (measured at iteration 1);
    at -3 x the blocks are indefinite too (-3.4; the matrix -5.2), and r^T P^-1 r < 0 at
    iteration 0. At dt = 1e300, (I + dt M K) u of the initial guess overflows: |r| = inf at
    iteration 0 (from rest, u = 0, the preconditioner's cofactors overflow instead and
    r^T P^-1 r is NaN). Before the guard the first two cases lost atoms within 3 steps, the
    third moved the atoms by NaN.
    """
    pack = packing(40, seed=2)
    with perturbed_lammps(pack, rng) as (lmp, bound):
        dt = 1e300 if factor is None else factor * bound
        if bounds is not None:
            smallest, smallest_block = spectra(lmp, dt * mobility(float(pack.radius.mean())))
            assert smallest < bounds[0]
            if bounds[1] == 0.0:
                assert smallest_block > 0.0
            else:
                assert smallest_block < bounds[1]
        lmp.command(f"timestep {dt!r}")
        lmp.command(IMPLICIT)
        with pytest.raises(Exception, match="ERROR") as raised:
            lmp.command("run 3 post no")
    message = str(raised.value)
    step, iteration, failed = breakdown(message)
    assert (step, failed) == (1, quantity), message
    assert (iteration >= 1) if where == "loop" else (iteration == 0), message
    assert f"dt = {dt:.6g}" in message, message
    if factor is not None:
        assert "not positive definite" in message and "use a positive time step" in message


SHEAR = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
newton on
processors 1 * 1
read_data {datafile}
change_box all triclinic
pair_style spg power 1.5
pair_coeff * *
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep {dt!r}
fix shear all deform 1 xy erate {rate!r} remap v
fix flow all spg/overdamped shear yes integrator implicit
thermo 10
run 10
{inject}
run 10
print "$(f_flow[1]:%.17g)" file iterations.txt screen no
"""

#: a NaN velocity of atom 7 from an input script: `set` parses no NaN, an atom variable holds it
INJECT = "variable nan atom (1e308*10)-(1e308*10)\nset atom 7 vx v_nan"


def test_breakdown_is_collective_on_two_ranks(packing, tmp_path: Path) -> None:
    """On two ranks the NaN velocity of one atom stops both, with one error, at step 11.

    N = 250 Hertz spheres at phi = 0.8 sheared at 10 x forward Euler's bound, split between
    two ranks along y (`processors 1 * 1`); after 10 steps atom 7 gets a NaN velocity. Its
    owner alone holds the NaN, but the residual is reduced over both ranks, so both reach
    error->all at the same place: `mpirun` exits with an error (a rank left waiting in a
    reduction would hang it to the timeout) and the log names the CG breakdown. The same run
    without the NaN (the control) passes (6 CG iterations a step measured in its second
    run).
    """
    pack = packing(250, seed=1)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        lmp.commands_string("fix probe all spg/overdamped safety 1\nrun 0 post no")
        bound = float(lmp.extract_fix("probe", 0, 0))
    finally:
        lmp.close()
    dt = 10.0 * bound
    rate = 0.1 / (20 * dt)
    for inject in (False, True):
        folder = tmp_path / ("nan" if inject else "control")
        folder.mkdir()
        script = folder / "in.shear"
        script.write_text(SHEAR.format(datafile=pack.datafile, dt=dt, rate=rate,
                                       inject=INJECT if inject else ""))
        if not inject:
            run_lmp(script, ranks=2, timeout=120.0)
            log = (folder / "log.lammps").read_text()
            assert "ERROR" not in log and "WARNING" not in log
            assert 1.0 <= float((folder / "iterations.txt").read_text()) <= 15.0
            continue
        # a hang would raise subprocess.TimeoutExpired instead
        with pytest.raises(subprocess.CalledProcessError):
            run_lmp(script, ranks=2, timeout=120.0)
        log = (folder / "log.lammps").read_text()
        assert breakdown(log) == (11, 0, "the residual norm |r| is not finite"), log[-2000:]
        assert log.count("CG breakdown") == 1, log[-2000:]


@pytest.mark.parametrize("tolerance", [None, "1e-12"], ids=["default", "tight"])
def test_normal_implicit_run_passes_the_guards(packing, rng, tolerance) -> None:
    """The guards leave a normal run alone: 20 steps at 10 x forward Euler's bound relax the
    perturbed packing with finite positions, at the default tolerance (1e-2) and at 1e-12,
    where the last residuals are near round-off (f_ID[1] measured 6.3 and 42.1 iterations a
    step). The trajectory is the one before the guard bit for bit (positions and velocities
    compared against a build without it): the guard only compares.
    """
    pack = packing(40, seed=2)
    extra = f" tolerance {tolerance}" if tolerance else ""
    with perturbed_lammps(pack, rng) as (lmp, bound):
        start_x = state(lmp).unwrapped
        lmp.commands_string(f"timestep {10.0 * bound!r}\n{IMPLICIT}{extra}\nrun 20 post no")
        end = state(lmp)
        iterations = lmp.extract_fix("flow", 0, 1, 0)
    moved: NDArray = end.unwrapped - start_x
    assert np.isfinite(end.x).all() and np.isfinite(end.v).all()
    assert np.abs(moved).max() > 0.0
    assert (2.0 < iterations < 15.0) if tolerance is None else (20.0 < iterations < 100.0)
