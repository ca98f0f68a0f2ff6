"""fix spg/overdamped integrator implicit adapt: the error-controlled step (ROS2).

The step (docs/model.md#the-adaptive-step) is the two-stage Rosenbrock method ROS2 with
its embedded first-order solution as error estimate, each step retried smaller until the
estimate is within the tolerance (a displacement, in units of the drag radius). The tests
check that a relaxing packing follows an independent stiff ODE solution (scipy BDF on the
numpy force law of ``spg_reference``) with an error that follows the tolerance; that under
shear the box tilt after every step is the integrated strain, through box flips, null steps
and retried steps; that one and two MPI ranks take the same steps; that a run resumed from a
restart file written after the step size changed continues as the run that re-read it; and
that bad keywords are errors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import run_lmp, start, state
from test_spg_implicit import Relaxation, euler_bound, perturbed, perturbed_lammps

from analysis.lammps_plugin import open_lammps

HERTZ = "power 1.5"


def adaptive_displacements(pack, x0: NDArray, times: NDArray, tol: float, jacobian: str,
                           dt0: float) -> tuple[NDArray, int, int]:
    """Unwrapped displacements of an adaptive relaxation at ``times`` (steps land on them:
    `sample`), and the steps accepted and retried."""
    with perturbed_lammps(pack, x0) as lmp:
        lmp.commands_string(
            f"timestep {dt0!r}\n"
            f"fix flow all spg/overdamped integrator implicit adapt {tol!r} "
            f"sample {float(times[1])!r} jacobian {jacobian}\n"
            "variable t equal time")
        out = [state(lmp).unwrapped]
        accepted = rejected = 0
        for target in times[1:]:
            lmp.command(f"fix stop all halt 1 v_t >= {float(target) * (1 - 1e-12)!r} "
                        "error continue message no")
            lmp.command("run 100000000 post no")
            assert lmp.get_thermo("time") == pytest.approx(float(target), rel=1e-12)
            out.append(state(lmp).unwrapped)
            accepted += int(lmp.extract_fix("flow", 0, 1, 5))
            rejected += int(lmp.extract_fix("flow", 0, 1, 6))
            lmp.command("unfix stop")
    out = np.array(out)
    return out - out[0], accepted, rejected


@pytest.mark.parametrize("jacobian", ["normal", "full"])
def test_adaptive_relaxation_error_follows_the_tolerance(packing, rng: np.random.Generator,
                                                         jacobian: str) -> None:
    """A perturbed Hertz packing relaxes along the BDF solution, within a few tolerances.

    N = 40 at phi = 0.8, every coordinate moved by 5% of the mean overlap and relaxed without
    shear, as in test_spg_implicit's BDF test, over 400 of forward Euler's stability bounds
    (several times the slowest relaxation). The adaptive step starts at one bound and lands
    on the 10 comparison times. At tolerances 1e-6 and 1e-7 (in units of the mean radius)
    the largest error of the displacements, a global error accumulated over hundreds of
    steps, is measured at 7.4 and 11 tolerances with the normal stiffness K as W's matrix
    and at 0.6 and 0.8 with the full Hessian H: bounded here by 20 and 2 tolerances, and
    falling at least 4-fold (measured 6.9 and 8.2) per decade of the tolerance. The steps
    grow as the tolerance^(-1/2) of a first-order error estimate (measured 660 and 2157
    with K).
    """
    pack = packing(40, seed=2)
    x0 = perturbed(pack, rng)
    with perturbed_lammps(pack, x0) as lmp:
        bound = euler_bound(lmp)
    ode = Relaxation(pack, x0)
    times = np.linspace(0.0, 400.0 * bound, 11)
    exact = ode.solve(times)
    ode.check_candidates(exact[-1].ravel())
    factor = 20.0 if jacobian == "normal" else 2.0
    errors = {}
    for tol in (1e-6, 1e-7):
        moved, accepted, _ = adaptive_displacements(pack, x0, times, tol, jacobian, bound)
        errors[tol] = np.abs(moved - exact).max()  # mean radius 1
        assert errors[tol] <= factor * tol, f"tolerance {tol}: error {errors[tol]:.3g}"
        assert accepted < 4000
    assert errors[1e-7] < errors[1e-6] / 4.0


SHEAR = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
newton on
processors 1 * 1
{begin}
pair_style spg {law}
pair_coeff * *
neighbor 0.45 bin
neigh_modify delay 0 every 1 check yes
timestep {dt!r}
variable tilt_rate equal {rate!r}*ly
variable dtilt equal v_tilt_rate*f_flow[3]
fix shear all deform 1 xy variable v_dtilt v_tilt_rate remap v flip yes
fix flow all spg/overdamped shear yes integrator implicit adapt {tol!r} sample {sample!r} {solve} &
    dtmax {dtmax!r}
compute press all pressure NULL virial
variable t equal time
fix out all print 1 "$(step) $(f_flow[4]) $(time:%.17g) $(dt:%.17g) $(xy:%.17g) $(lx:%.17g) &
$(ly:%.17g) $(c_press[4]:%.17g) $(c_press[1]:%.17g) $(c_press[2]:%.17g)" &
file {out} screen no
fix samples all spg/sample f_flow[4] "$(step) $(f_flow[4]) $(time:%.17g) $(dt:%.17g) &
$(xy:%.17g) $(lx:%.17g) $(ly:%.17g) $(c_press[4]:%.17g) $(c_press[1]:%.17g) &
$(c_press[2]:%.17g)" file {out}.samples screen no title "# the steps on a sample"
fix stop all halt 1 v_t >= {t_end!r} error continue message no
run 100000000
print "$(f_flow[6]) $(f_flow[7]) $(f_flow[8])" file {counts} screen no
{end}
"""


def shear_script(folder: Path, datafile: Path | None, restart: Path | None, *, rate: float,
                 dt: float, t_end: float, tol: float = 1e-4, out: str = "rows.txt",
                 counts: str = "counts.txt", end: str = "", solve: str = "") -> Path:
    """An adaptive shear run of Hertz spheres, every step's row printed to ``out``;
    ``solve``: extra keywords of the fix (e.g. the CG tolerance)."""
    begin = (f"read_data {datafile}\nchange_box all triclinic" if restart is None
             else f"read_restart {restart}")
    script = folder / f"in.{out}"
    script.write_text(SHEAR.format(begin=begin, law=HERTZ, dt=dt, rate=rate, tol=tol,
                                   sample=0.01 / rate, dtmax=0.005 / rate, out=out,
                                   counts=counts, t_end=t_end * (1 - 1e-12), end=end,
                                   solve=solve))
    return script


def rows(path: Path) -> NDArray:
    """step, on_sample, time, dt, xy, lx, ly, P_xy, P_xx, P_yy per printed step."""
    return np.loadtxt(path, ndmin=2)


def test_adaptive_box_tilt_is_the_integrated_strain(packing, tmp_path: Path) -> None:
    """After every step the tilt is the start tilt plus rate Ly times the summed steps.

    N = 250 Hertz spheres at phi = 0.8 sheared to a strain of 0.7 (the box flips at 0.5)
    with a first step 20 times what the tolerance allows, so that the run begins with
    retried steps. Each printed row (the end of a step) must have xy, up to whole box
    lengths, equal to rate Ly t to 1e-12 of Ly, t the time, which must be the sum of the
    accepted steps (the dt column of steps that moved the time) to 1e-12; steps that end on
    a sample must be at multiples of the sample strain 0.01.
    """
    pack = packing(250, seed=1)
    rate = 1e-4
    script = shear_script(tmp_path, pack.datafile, None, rate=rate, dt=0.005 / rate,
                          t_end=0.7 / rate)
    run_lmp(script, timeout=300.0)
    r = rows(tmp_path / "rows.txt")
    rejected, accepted, null = np.loadtxt(tmp_path / "counts.txt")[[1, 0, 2]]
    assert rejected >= 1 and null >= 1 and accepted > 70
    step, on_sample, t, dt, xy, lx, ly = (r[:, k] for k in range(7))
    expected = rate * ly * t  # the start tilt is 0
    wrapped = xy - lx * np.round((xy - expected) / lx)
    np.testing.assert_allclose(wrapped, expected, rtol=0.0, atol=1e-12 * ly[0])
    assert np.any(np.abs(xy - expected) > 0.5 * lx[0])  # the box flipped
    moved = np.diff(np.concatenate([[0.0], t])) > 0.0
    np.testing.assert_allclose(np.cumsum(np.where(moved, dt, 0.0)), t, rtol=1e-12, atol=0.0)
    samples = rate * t[on_sample == 1] / 0.01
    np.testing.assert_allclose(samples, np.round(samples), rtol=0.0, atol=1e-9)
    assert len(samples) == 70
    # fix spg/sample prints those steps, and only those, with the virial of each
    lines = (tmp_path / "rows.txt.samples").read_text().splitlines()
    assert lines[0] == "# the steps on a sample"
    every = [line for line in (tmp_path / "rows.txt").read_text().splitlines()
             if not line.startswith("#") and line.split()[1] == "1"]
    assert lines[1:] == every


def test_adaptive_steps_agree_on_one_and_two_ranks(packing, tmp_path: Path) -> None:
    """One and two ranks (split along y) take the same steps and the same stress, to 1e-8.

    The run of the tilt test, retried steps included: the step sizes come from global
    maxima, so both ranks accept, retry and rebuild at the same steps; the sums of forces
    and dot products differ in order only, so the stress agrees to round-off (bounded by
    1e-8 of the largest |P_xy|) and the step sizes to 1e-8. The CG solves go to 1e-6 of the
    error tolerance here: at a tenth, a solve that stops one CG iteration earlier on one
    rank count (the residual crosses its target at round-off) moved the step sizes by a few
    1e-6 and the stress by a few 1e-8 (measured after the flip).
    """
    pack = packing(250, seed=1)
    rate = 1e-4
    out = {}
    for ranks in (1, 2):
        folder = tmp_path / f"ranks{ranks}"
        folder.mkdir()
        script = shear_script(folder, pack.datafile, None, rate=rate, dt=0.005 / rate,
                              t_end=0.7 / rate, solve="tolerance 1e-6")
        run_lmp(script, ranks=ranks, timeout=300.0)
        out[ranks] = rows(folder / "rows.txt"), np.loadtxt(folder / "counts.txt")
    (serial, counts1), (parallel, counts2) = out[1], out[2]
    np.testing.assert_array_equal(counts1, counts2)
    assert counts1[1] >= 1  # retried steps
    assert serial.shape == parallel.shape
    np.testing.assert_array_equal(parallel[:, :2], serial[:, :2])
    np.testing.assert_array_equal(rows(tmp_path / "ranks2/rows.txt.samples")[:, :2],
                                  serial[serial[:, 1] == 1, :2])
    np.testing.assert_allclose(parallel[:, 2:4], serial[:, 2:4], rtol=1e-8)
    scale = np.abs(serial[:, 7]).max()
    assert np.abs(parallel[:, 7:] - serial[:, 7:]).max() <= 1e-8 * scale


def test_adaptive_solves_ask_the_same_residual_at_any_system_size(packing,
                                                                 tmp_path: Path) -> None:
    """The packing and its 2 x 2 x 2 replica take the same steps with the same CG work.

    The replica is the same periodic system, so its motion is that of the packing, copied:
    the same errors, steps and, with the solves stopped on the largest residual of an atom
    (the norm of the error estimate), the same CG iterations per solve. A stop on the
    2-norm of the whole residual, sqrt(8) times larger on the replica, asked it for more
    iterations per solve (+33% here; 3x at N = 9600, power5 at 1e-7).
    """
    pack = packing(250, seed=1)
    rate = 1e-6
    out = {}
    for copies in (1, 2):
        folder = tmp_path / f"copies{copies}"
        folder.mkdir()
        script = shear_script(folder, pack.datafile, None, rate=rate, dt=0.005 / rate,
                              t_end=0.1 / rate, tol=1e-3,
                              end=f'print "$(f_flow[1])" file {folder / "cg.txt"} screen no')
        script.write_text(script.read_text().replace(
            "change_box all triclinic",
            f"change_box all triclinic\nreplicate {copies} {copies} {copies}"))
        run_lmp(script, timeout=300.0)
        out[copies] = np.loadtxt(folder / "counts.txt"), float(np.loadtxt(folder / "cg.txt"))
    (counts, cg), (replica_counts, replica_cg) = out[1], out[2]
    accepted, replica_accepted = counts[0], replica_counts[0]
    assert accepted > 20 and counts[1] >= 1  # retried steps too
    assert abs(replica_accepted - accepted) <= 2
    assert replica_cg == pytest.approx(cg, rel=0.1), (cg, replica_cg)


def test_adaptive_resume_continues_as_the_run_that_reread_its_checkpoint(
        packing, tmp_path: Path) -> None:
    """A run resumed from a restart file continues bit for bit as the run that re-read it.

    Run A shears to a strain of 0.3, writes a restart file, re-reads it (`clear`,
    `read_restart`, as the campaign's launcher does at every checkpoint) and goes on to 0.6;
    run B, another process, reads A's restart file and goes on to 0.6. B's rows must equal
    A's after the checkpoint bit for bit. The step size has changed before the checkpoint
    (from the start step), and the step proposed there is restart state: the first three
    steps after it equal those of run C, which never stopped, to 1e-9 (they would start from
    LAMMPS's last dt, 5.5 times larger, otherwise). Later steps part at the CG tolerance:
    read_restart changes the last bit of the coordinates, and a solve that stops one
    iteration earlier moves the next error estimate (2e-5 at the fourth step).
    """
    pack = packing(250, seed=1)
    rate = 1e-4
    restart = tmp_path / "checkpoint.restart"
    first = shear_script(tmp_path, pack.datafile, None, rate=rate, dt=0.005 / rate,
                         t_end=0.3 / rate, out="a1.txt", counts="a1c.txt",
                         end=f"write_restart {restart}\nclear")
    # the second half of A, in the same process after the clear; read_restart restores dt
    second = shear_script(tmp_path, None, restart, rate=rate, dt=0.005 / rate,
                          t_end=0.6 / rate, out="a2.txt", counts="a2c.txt")
    combined = tmp_path / "in.A"
    combined.write_text(first.read_text() + second.read_text().replace("timestep", "# timestep"))
    run_lmp(combined, timeout=300.0)
    resumed = shear_script(tmp_path, None, restart, rate=rate, dt=0.005 / rate,
                           t_end=0.6 / rate, out="b.txt", counts="bc.txt")
    resumed.write_text(resumed.read_text().replace("timestep", "# timestep"))
    run_lmp(resumed, timeout=300.0)
    whole = shear_script(tmp_path, pack.datafile, None, rate=rate, dt=0.005 / rate,
                         t_end=0.6 / rate, out="c.txt", counts="cc.txt")
    run_lmp(whole, timeout=300.0)

    a1, a2, b, c = (rows(tmp_path / name) for name in ("a1.txt", "a2.txt", "b.txt", "c.txt"))
    np.testing.assert_array_equal(b, a2)
    assert a1[-1, 3] != 0.005 / rate  # the step changed before the checkpoint
    # the first steps after the checkpoint (a2's first row is its setup's) against C's
    after = c[:, 2] > a1[-1, 2] * (1 + 1e-12)
    np.testing.assert_allclose(a2[1:4, 3], c[after][:3, 3], rtol=1e-9)
    assert abs(a2[0, 3] / a2[1, 3] - 1.0) > 0.1  # LAMMPS's last dt is not the next step


@pytest.mark.parametrize(
    "arguments, fragment",
    [
        ("adapt 1e-4", "adapt needs integrator implicit"),
        ("integrator implicit adapt -1", "adapt must be >= 0"),
        ("integrator implicit dtmax 10", "give .adapt <tolerance>. too"),
        ("integrator implicit adapt 1e-4 jacobian exact", "jacobian must be normal or full"),
        ("integrator implicit adapt 1e-4 sample -1", "sample must be >= 0"),
    ],
)
def test_adaptive_keyword_errors(packing, arguments: str, fragment: str) -> None:
    lmp = open_lammps()
    try:
        start(lmp, packing(40, seed=2).datafile, HERTZ)
        with pytest.raises(Exception, match=fragment):
            lmp.command(f"fix flow all spg/overdamped {arguments}")
    finally:
        lmp.close()
