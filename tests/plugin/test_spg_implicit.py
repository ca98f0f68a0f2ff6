"""fix spg/overdamped integrator implicit: linearly implicit Euler, normal contact stiffness.

Each step solves (I + dt M K) u = M (f - K dx_affine) by conjugate gradients, K the normal part
of the contact Hessian, and moves x += dt u. The tests check that one step is that linear
solve (K assembled in numpy); that a relaxing packing follows an independent stiff ODE
solution (scipy BDF on the numpy force law of ``spg_reference``) at first order in dt with
steps several times forward Euler's stability bound, at which Euler itself blows up; that a
sheared run gives the same stress curve on one and two MPI ranks, to round-off; that the
near-field drag, which the implicit step cannot linearize, is refused; that bad keywords are
errors; and that f_ID[1] reports the CG iterations, more of them at a tighter tolerance.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from spg_lammps import energy, run_lmp, set_positions, start, state
from spg_reference import (
    HERTZ,
    Contacts,
    atom_forces,
    find_contacts,
    mobility,
    pair_forces,
)

from analysis.lammps_plugin import open_lammps


def perturbed(pack, rng: np.random.Generator, fraction: float = 0.05) -> NDArray:
    """The packing's positions moved by Gaussian noise of ``fraction`` x the mean overlap.

    The overlap is h = eps Rc; the noise has zero mean over the atoms, so it does not
    translate the packing (a zero mode that would never relax).
    """
    c = find_contacts(pack.x, pack.radius, pack.box)
    noise = rng.normal(0.0, fraction * float(np.mean(c.eps * c.rc)), pack.x.shape)
    return pack.x + noise - noise.mean(axis=0)


@contextmanager
def perturbed_lammps(pack, x0: NDArray):
    """A LAMMPS instance holding ``pack`` under Hertz contacts, its atoms moved to ``x0``."""
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        set_positions(lmp, x0)
        yield lmp
    finally:
        lmp.close()


def euler_bound(lmp) -> float:
    """Forward Euler's stability bound 2 / (M lambda_max) at the present positions.

    f_ID of `fix spg/overdamped` with `safety 1` (the default `bound lanczos`): Lanczos's
    estimate of lambda_max of the Hessian, so f_ID is the bound itself, not a fraction of it.
    """
    lmp.commands_string("fix probe all spg/overdamped safety 1\nrun 0 post no")
    bound = lmp.extract_fix("probe", 0, 0)
    lmp.command("unfix probe")
    return float(bound)


def assemble(c: Contacts, blocks: NDArray, n: int) -> NDArray:
    """A (3n, 3n) matrix with the pattern of a Hessian of pair energies.

    Each contact's block (``blocks``, shape (P, 3, 3)) is added at (a, a) and (b, b) and
    subtracted at (a, b) and (b, a).
    """
    out = np.zeros((n, n, 3, 3))
    np.add.at(out, (c.i, c.i), blocks)
    np.add.at(out, (c.j, c.j), blocks)
    np.add.at(out, (c.i, c.j), -blocks)
    np.add.at(out, (c.j, c.i), -blocks)
    return out.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)


class Relaxation:
    """dx/dt = M F(x) of a perturbed packing, from the numpy force law of ``spg_reference``.

    The contacts are looked for once, among all pairs (each periodic image) closer than
    1.1 (Ra + Rb) at the start; each evaluation keeps those that overlap. Displacements here
    are a few 1e-2 of a radius, far below the 0.1 R margin, which :meth:`check_candidates`
    confirms at the end. The state is the displacement y = x - x0, so that scipy's relative
    tolerance applies to the displacement and not to the position in the box.
    """

    def __init__(self, pack, x0: NDArray, law=HERTZ) -> None:
        self.pack, self.x0, self.law = pack, x0, law
        self.mobility = mobility(float(pack.radius.mean()))
        near = find_contacts(x0, 1.1 * pack.radius, pack.box)
        self.i, self.j, self.image = near.i, near.j, near.image
        self.shift = near.image @ pack.box.h.T
        ri, rj = pack.radius[self.i], pack.radius[self.j]
        self.radsum, self.rc = ri + rj, ri * rj / (ri + rj)

    def contacts(self, y: NDArray) -> Contacts:
        """The overlapping candidate pairs at x0 + y (y flat, length 3N)."""
        x = self.x0 + y.reshape(-1, 3)
        d = x[self.i] - x[self.j] - self.shift
        r = np.linalg.norm(d, axis=1)
        eps = (self.radsum - r) / self.rc
        on = eps > 0.0
        return Contacts(self.i[on], self.j[on], self.image[on], d[on], r[on], self.rc[on],
                        eps[on])

    def force(self, y: NDArray) -> NDArray:
        """Net elastic force on each atom, shape (N, 3)."""
        c = self.contacts(y)
        return atom_forces(c, pair_forces(c, self.law), self.pack.n)

    def rate(self, _t: float, y: NDArray) -> NDArray:
        """dy/dt = M F, flat."""
        return self.mobility * self.force(y).ravel()

    def jacobian(self, _t: float, y: NDArray) -> NDArray:
        """d(M F)/dy = -M H, with the full Hessian H (normal and tangential parts).

        The force on a from b is f(h) n with h = Ra + Rb - r, n = d / r, so
        d(f n)/dd = -f'(h) n n^T + (f / r) (I - n n^T) =: B, and dF_a/dx_a = B,
        dF_a/dx_b = -B, dF_b/dx_b = B, dF_b/dx_a = -B.
        """
        c = self.contacts(y)
        nn = np.einsum("pk,pl->pkl", c.normal, c.normal)
        kn = self.law.stiffness(c.eps, c.rc)[:, None, None]
        kt = (self.law.force(c.eps, c.rc) / c.r)[:, None, None]
        return self.mobility * assemble(c, -kn * nn + kt * (np.eye(3)[None] - nn), self.pack.n)

    def solve(self, times: NDArray) -> NDArray:
        """Displacements at ``times``, shape (len(times), N, 3): BDF, rtol 1e-10, atol 1e-15."""
        sol = solve_ivp(self.rate, (0.0, times[-1]), np.zeros(3 * self.pack.n), method="BDF",
                        t_eval=times, jac=self.jacobian, rtol=1e-10, atol=1e-15)
        assert sol.success, sol.message
        return sol.y.T.reshape(len(times), self.pack.n, 3)

    def check_candidates(self, y: NDArray) -> None:
        """No pair outside the candidates overlaps at x0 + y."""
        every = find_contacts(self.x0 + y.reshape(-1, 3), self.pack.radius, self.pack.box)
        assert len(every.i) == len(self.contacts(y.ravel()).i)


def implicit_displacements(pack, x0: NDArray, dt: float, chunk: int, samples: int,
                           extra: str = "") -> tuple[NDArray, float]:
    """Unwrapped displacements of LAMMPS's implicit run every ``chunk`` steps, and f_ID[1].

    Displacements are taken from LAMMPS's own unwrapped start (read_data may give atoms at an
    edge an image flag that the perturbed positions no longer match).
    """
    with perturbed_lammps(pack, x0) as lmp:
        lmp.commands_string(f"timestep {dt!r}\n"
                            f"fix flow all spg/overdamped integrator implicit {extra}")
        out = [state(lmp).unwrapped]
        for _ in range(samples):
            lmp.command(f"run {chunk} post no")
            out.append(state(lmp).unwrapped)
        iterations = lmp.extract_fix("flow", 0, 1, 0)
    out = np.array(out)
    return out - out[0], iterations


def test_implicit_relaxation_follows_bdf(packing, rng: np.random.Generator) -> None:
    """A perturbed Hertz packing relaxes along the BDF solution, at first order in dt.

    N = 40 at phi = 0.8, every coordinate moved by 5% of the mean overlap, relaxed without
    shear. The reference is scipy's BDF (rtol 1e-10) on dx/dt = M F(x) with the numpy force
    law and Hessian of ``spg_reference`` (nothing from the plugin). LAMMPS runs the implicit
    step at dt = 10, 5 and 2.5 x forward Euler's stability bound 2 / (M lambda_max); the
    displacements are compared at 10 times up to t = 400 bounds (40 of the coarsest steps),
    about 800 contact relaxation times 1 / (M k_mean) and several times the slowest
    relaxation of this packing (the reference's force falls below 1% of its start).

    The step is first order (linearly implicit Euler, whose matrix also leaves out the
    tangential part of the Hessian). Solved to a CG tolerance of 1e-10, so that what is
    measured is the step's own error, the largest error is a few % of the largest
    displacement and halves with dt; between the two finer steps, where the slowest modes
    are well resolved, by a factor within 10% of 2 (a 5% error in the mobility of the
    right-hand side gives 1.69 there). The default tolerance (1e-2) adds 6% to the coarse
    run's error. Forward Euler at the coarse dt blows up within a few steps.
    """
    pack = packing(40, seed=2)
    x0 = perturbed(pack, rng)
    with perturbed_lammps(pack, x0) as lmp:
        bound = euler_bound(lmp)
        lammps_force = state(lmp).f

    ode = Relaxation(pack, x0)
    # the two implementations agree on the force at the start (so the rest tests the step)
    reference_force = ode.force(np.zeros(3 * pack.n))
    np.testing.assert_allclose(lammps_force, reference_force, rtol=0.0,
                               atol=1e-12 * np.abs(reference_force).max())

    dt, steps, samples = 10.0 * bound, 40, 10
    times = np.linspace(0.0, steps * dt, samples + 1)
    exact = ode.solve(times)
    ode.check_candidates(exact[-1].ravel())
    final_force = ode.force(exact[-1].ravel())
    assert np.abs(final_force).max() < 1e-2 * np.abs(reference_force).max()  # relaxed
    scale = np.abs(exact).max()

    runs = {}
    for refine, tolerance in ((1, "1e-10"), (2, "1e-10"), (4, "1e-10"), (1, None)):
        runs[refine, tolerance], _ = implicit_displacements(
            pack, x0, dt / refine, steps * refine // samples, samples,
            f"tolerance {tolerance}" if tolerance else "")
    errors = [np.abs(runs[refine, "1e-10"] - exact).max() / scale for refine in (1, 2, 4)]
    assert errors[0] < 0.10  # dt = 10 x the bound; measured 0.043
    assert errors[1] < 0.05  # dt = 5 x the bound; measured 0.024
    assert 1.6 < errors[0] / errors[1] < 2.5  # measured 1.77
    assert 1.8 < errors[1] / errors[2] < 2.2  # measured 1.95
    # the default CG tolerance adds little to the error of the step itself (measured 0.045)
    assert np.abs(runs[1, None] - exact).max() / scale < 1.1 * errors[0]

    # forward Euler at the coarse dt: 10 x its bound, the stiffest mode grows 19-fold a step
    with perturbed_lammps(pack, x0) as lmp:
        lmp.commands_string(f"timestep {dt!r}\nfix flow all spg/overdamped\nrun 0 post no")
        e0 = energy(lmp)
        try:
            lmp.command("run 5 post no")
            blown_up = not energy(lmp) < 10.0 * e0
        except Exception as error:  # atoms thrown out of the box
            blown_up = "Lost atoms" in str(error)
    assert blown_up


def test_implicit_step_solves_the_documented_system(packing, rng: np.random.Generator) -> None:
    """One step from rest is dt u with (I + dt M K) u = M f, K the normal contact stiffness.

    K is assembled in numpy from ``spg_reference``: per contact the block (df/dh) n n^T, added
    to the diagonal blocks of both atoms and subtracted from the off-diagonal ones (the
    tangential part -(f/r) (I - n n^T) is left out, as the scheme says). The step is 10 x
    forward Euler's bound, solved to a CG tolerance of 1e-12; LAMMPS's displacement and
    velocity after `run 1` must be the numpy solution to 1e-9. A wrong mobility, a missing
    contact or the full Hessian in place of K would each show far above that.
    """
    pack = packing(40, seed=2)
    x0 = perturbed(pack, rng)
    with perturbed_lammps(pack, x0) as lmp:
        dt = 10.0 * euler_bound(lmp)
        before = state(lmp)
        lmp.commands_string(f"timestep {dt!r}\n"
                            "fix flow all spg/overdamped integrator implicit tolerance 1e-12\n"
                            "run 1 post no")
        after = state(lmp)
    ode = Relaxation(pack, x0)
    c = ode.contacts(np.zeros(3 * pack.n))
    nn = np.einsum("pk,pl->pkl", c.normal, c.normal)
    k = assemble(c, HERTZ.stiffness(c.eps, c.rc)[:, None, None] * nn, pack.n)
    m = ode.mobility
    rhs = m * ode.force(np.zeros(3 * pack.n)).ravel()
    u = np.linalg.solve(np.eye(3 * pack.n) + dt * m * k, rhs).reshape(-1, 3)
    np.testing.assert_allclose(after.v, u, rtol=0.0, atol=1e-9 * np.abs(u).max())
    np.testing.assert_allclose(after.unwrapped - before.unwrapped, dt * u, rtol=0.0,
                               atol=1e-9 * dt * np.abs(u).max())
    # the check tells K from the full Hessian: with it the step would differ by far more
    hessian = -ode.jacobian(0.0, np.zeros(3 * pack.n)) / m
    u_full = np.linalg.solve(np.eye(3 * pack.n) + dt * m * hessian, rhs).reshape(-1, 3)
    assert np.abs(u_full - u).max() > 1e-2 * np.abs(u).max()  # measured 0.09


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
compute press all pressure NULL virial
fix out all print 5 "$(step) $(xy:%.17g) $(c_press[1]:%.17g) $(c_press[2]:%.17g) &
$(c_press[3]:%.17g) $(c_press[4]:%.17g) $(c_press[5]:%.17g) $(c_press[6]:%.17g)" &
file stress.txt screen no
thermo 50
run {steps}
print "$(f_flow[1]:%.17g)" file iterations.txt screen no
"""


def test_implicit_step_agrees_on_one_and_two_ranks(packing, tmp_path: Path) -> None:
    """A sheared implicit run gives the same stress curve on 1 and 2 ranks, to 1e-10.

    Not bit for bit: the ranks sum forces and dot products in another order, so the curves
    differ at round-off (measured 2e-13 of the largest |sigma_xy|).

    N = 250 Hertz spheres at phi = 0.8 sheared to a strain of 0.7 in 200 steps of 10 x forward
    Euler's bound (the box flips once, at strain 0.5). The CG solve then runs over atoms split
    between two ranks along y (`processors 1 * 1`), so that the ghosts across the sheared
    boundary come from the other rank: its matrix products need the ghosts' vectors (forward
    communication) and sum the ghosts' contributions back (reverse communication), and its
    dot products are reduced over all ranks. Every stress component, printed every 5 steps,
    must agree with the serial run to round-off, 1e-10 of the largest |sigma_xy| (a missing
    ghost contribution would change the stress of the first step by far more), and the mean
    CG iterations to within a few steps taking one iteration more or less.
    """
    pack = packing(250, seed=1)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        bound = euler_bound(lmp)
    finally:
        lmp.close()
    dt, steps, strain = 10.0 * bound, 200, 0.7
    rate = strain / (steps * dt)
    curves, iterations = [], []
    for ranks in (1, 2):
        folder = tmp_path / f"ranks{ranks}"
        folder.mkdir()
        script = folder / "in.shear"
        script.write_text(SHEAR.format(datafile=pack.datafile, dt=dt, rate=rate, steps=steps))
        run_lmp(script, ranks=ranks, timeout=120.0)
        curves.append(np.loadtxt(folder / "stress.txt", ndmin=2))
        iterations.append(float((folder / "iterations.txt").read_text()))
    serial, parallel = curves
    assert serial.shape == parallel.shape == (steps // 5 + 1, 8)
    np.testing.assert_array_equal(parallel[:, 0], serial[:, 0])
    assert np.any(np.diff(serial[:, 1]) < 0.0)  # the box flipped
    np.testing.assert_allclose(parallel[:, 1], serial[:, 1], rtol=1e-14)
    sigma_xy = -serial[:, 5]
    assert sigma_xy[len(sigma_xy) // 2:].mean() > 0.0  # the packing resists the shear
    difference = np.abs(parallel[:, 2:] - serial[:, 2:]).max()
    assert difference <= 1e-10 * np.abs(sigma_xy).max()
    assert iterations[0] > 1.0
    assert iterations[1] == pytest.approx(iterations[0], abs=0.05)


def test_reading_f_id_leaves_the_implicit_trajectory_alone(packing, tmp_path: Path) -> None:
    """f_ID of an implicit run (its step scale, from the current contacts) may be read every
    step, by thermo or fix halt, without changing what the next step solves with.

    The step solves with the contact stiffness K stored at the step's force evaluation;
    f_ID used to recompute and store K at the positions after the affine step, so a run
    printing f_ID every step parted from one that did not (by 20% of sigma_xy at a strain of
    0.7). Both runs here must be equal bit for bit.
    """
    pack = packing(250, seed=1)
    curves = []
    for every in (0, 1):
        lmp = open_lammps()
        try:
            start(lmp, pack.datafile, HERTZ.pair_style)
            bound = euler_bound(lmp)
            dt, steps = 10.0 * bound, 100
            lmp.commands_string(f"""
                change_box all triclinic
                timestep {dt!r}
                fix shear all deform 1 xy erate {0.35 / (steps * dt)!r} remap v
                fix flow all spg/overdamped shear yes integrator implicit
                fix curve all print 5 "$(c_press[4]:%.17g)" file {tmp_path / f"{every}.txt"} &
                    screen no
                thermo_style custom step f_flow
                thermo {every}
                run {steps}
                """)
            curves.append(np.loadtxt(tmp_path / f"{every}.txt"))
        finally:
            lmp.close()
    quiet, loud = curves
    assert quiet.size > 10 and np.abs(quiet).max() > 0.0
    np.testing.assert_array_equal(loud, quiet)


def test_f_id_2_is_forward_eulers_bound_whatever_the_integrator(packing) -> None:
    """f_ID[2] is forward Euler's stability bound (the workflow records it at the end of every
    shear run and chooses the next run's integrator by it): an implicit fix gives the same
    value as f_ID of an Euler fix with safety 1, while its own f_ID is another scale."""
    lmp = open_lammps()
    try:
        start(lmp, packing(250, seed=1).datafile, HERTZ.pair_style)
        bound = euler_bound(lmp)
        lmp.commands_string("fix probe all spg/overdamped integrator implicit\nrun 0 post no")
        assert lmp.extract_fix("probe", 0, 1, 1) == pytest.approx(bound, rel=1e-12)
        assert lmp.extract_fix("probe", 0, 0) != pytest.approx(bound, rel=1e-2)
    finally:
        lmp.close()


PAIR = """
units lj
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block 0 10 0 10 0 10
create_box 1 box
create_atoms 1 single 5 5 5
create_atoms 1 single 5.8 5 5
pair_style spg power 1.5 {nearfield}
pair_coeff * *
timestep 1.0
"""


@pytest.mark.parametrize("nearfield", ["ehd yes", "mu 0.1"])
def test_implicit_refuses_the_near_field_drag(lmp, nearfield: str) -> None:
    """With EHD or friction, `integrator implicit` stops at the run's set-up with an error.

    The near-field drag depends on the velocities, which the linearly implicit step does not
    solve for; the same pair runs with the (default) Euler integrator.
    """
    lmp.commands_string(PAIR.format(nearfield=nearfield))
    lmp.commands_string("fix euler all spg/overdamped integrator euler\nrun 0 post no\n"
                        "unfix euler")
    lmp.command("fix flow all spg/overdamped integrator implicit")
    with pytest.raises(Exception, match="ERROR") as raised:
        lmp.command("run 0 post no")
    assert "does not support the near-field drag" in str(raised.value)


@pytest.mark.parametrize(("arguments", "fragment"), [
    ("integrator rk4", "integrator must be euler or implicit"),
    ("integrator euler safety 2", "safety must be in (0, 1]"),
    ("tolerance 0", "tolerance must be in (0, 1)"),
], ids=["unknown integrator", "euler safety above one", "zero tolerance"])
def test_integrator_keyword_errors(lmp, arguments: str, fragment: str) -> None:
    """Bad integrator keywords fail when the fix is defined; implicit allows safety > 1.

    For forward Euler, safety is the fraction of the stability bound and must be <= 1; for
    the implicit step it scales an accuracy time, which may exceed 1 (the control case).
    """
    lmp.commands_string(PAIR.format(nearfield=""))
    lmp.command("fix ok all spg/overdamped integrator implicit safety 2 tolerance 1e-6")
    with pytest.raises(Exception, match="ERROR") as raised:
        lmp.command(f"fix bad all spg/overdamped {arguments}")
    assert fragment in str(raised.value), str(raised.value)


def test_implicit_cg_iterations_are_reported(packing, rng: np.random.Generator) -> None:
    """f_ID[1] is the mean CG iterations per step: > 1, finite, and more at a tighter tolerance.

    The perturbed 40-sphere packing relaxes for 20 steps at 10 x forward Euler's bound, where
    the block-Jacobi preconditioner alone is not the inverse; tolerance 1e-10 must take more
    iterations than 1e-4. Forward Euler does no CG: its f_ID[1] is 0.
    """
    pack = packing(40, seed=2)
    x0 = perturbed(pack, rng)
    with perturbed_lammps(pack, x0) as lmp:
        bound = euler_bound(lmp)
        lmp.commands_string(f"timestep {bound!r}\nfix flow all spg/overdamped\nrun 2 post no")
        assert lmp.extract_fix("flow", 0, 1, 0) == 0.0
    counts = {}
    for tolerance in ("1e-4", "1e-10"):
        _, counts[tolerance] = implicit_displacements(pack, x0, 10.0 * bound, 20, 1,
                                                      f"tolerance {tolerance}")
    assert all(np.isfinite(c) and c > 1.0 for c in counts.values()), counts
    assert counts["1e-10"] > counts["1e-4"], counts
