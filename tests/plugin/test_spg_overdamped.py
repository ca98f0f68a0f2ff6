"""fix spg/overdamped: inertialess forward Euler, u = gdot (y - ylo) e_x + M f.

Checks the affine motion of non-touching spheres through many box flips, Lees-Edwards
consistency of a contact that straddles the y boundary, the relaxation of a compressed pair
against an independent ODE solution, and the time-step independence of the steady stress
(at a high rate) and of the start-up stress (at a low rate, where stability sets dt).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from spg_lammps import State, start, state
from spg_reference import (
    HERTZ,
    Box,
    Law,
    minimum_image,
    mobility,
    polydisperse_radii,
    write_data,
)

from analysis.lammps_plugin import open_lammps


def dilute(n: int, side: float, seed: int) -> tuple[NDArray, NDArray]:
    """``n`` polydisperse spheres at random in a cube, at least 0.5 apart (surface gap)."""
    rng = np.random.default_rng(seed)
    radii = polydisperse_radii(n, rng)
    x = np.empty((n, 3))
    k = 0
    while k < n:
        trial = rng.uniform(0.0, side, 3)
        d = minimum_image(x[:k] - trial, Box(np.zeros(3), np.full(3, side)))
        if np.all(np.linalg.norm(d, axis=1) > radii[:k] + radii[k] + 0.5):
            x[k] = trial
            k += 1
    return x, radii


def test_dilute_spheres_move_affinely_through_box_flips(tmp_path: Path) -> None:
    """Without contacts every sphere follows x(t) = x0 + gdot (y0 - ylo) t exactly.

    The strain reaches 4, so the box flips four times (xy passes Lx/2), and the fastest spheres
    cross the x boundary several times; unwrapped positions use the image flags.
    """
    side, gdot, dt = 40.0, 0.01, 1.0
    x0, radii = dilute(40, side, seed=3)
    box = Box(np.zeros(3), np.full(3, side))
    lmp = open_lammps()
    try:
        start(lmp, write_data(tmp_path / "dilute.data", box, x0, radii))
        lmp.commands_string(f"""
            change_box all triclinic
            timestep {dt}
            fix shear all deform 1 xy erate {gdot} remap v
            fix flow all spg/overdamped shear yes
            """)
        tilts, steps = [], 0
        for _ in range(8):
            lmp.command("run 50 post no")
            steps += 50
            s = state(lmp)
            tilts.append(s.box.tilts[0])
            t = steps * dt
            assert np.all(s.f == 0.0)
            expected = x0.copy()
            expected[:, 0] += gdot * (x0[:, 1] - box.lo[1]) * t
            np.testing.assert_allclose(s.unwrapped, expected, rtol=0.0, atol=1e-9)
            np.testing.assert_allclose(s.v[:, 0], gdot * (s.x[:, 1] - s.box.lo[1]), rtol=1e-14)
            np.testing.assert_array_equal(s.v[:, 1:], 0.0)
    finally:
        lmp.close()
    flips = int(np.sum(np.diff(tilts) < 0.0))
    assert flips >= 3
    assert np.abs(s.image[:, 0]).max() >= 3
    assert np.all(s.image[:, 1:] == 0)


def pair_across(y_center: float, tmp_path: Path, name: str) -> Path:
    """Data file of a compressed pair centred at height ``y_center`` in a 12^3 box, at rest.

    At rest, the pair straddling the y boundary would have a relative velocity gdot Ly through
    the Lees-Edwards images; the fix starts from the affine flow instead (the drag of the first
    step uses it), so both pairs start alike.
    """
    radii = np.array([1.0, 0.8])
    rc = radii.prod() / radii.sum()
    n = np.array([0.5, -0.8, 0.3])
    n /= np.linalg.norm(n)
    r = radii.sum() - 0.3 * rc
    center = np.array([6.0, y_center, 6.0])
    x = np.array([center + 0.5 * r * n, center - 0.5 * r * n])
    box = Box(np.zeros(3), np.full(3, 12.0))
    return write_data(tmp_path / name, box, np.mod(x, 12.0), radii)


def sheared_pair_history(datafile: Path, chunks: int, gdot: float) -> list[State]:
    """States of a sheared pair (piecewise, EHD and friction) after each chunk of 25 steps."""
    lmp = open_lammps()
    out = []
    try:
        start(lmp, datafile, "piecewise ehd yes mu 0.1")
        lmp.commands_string(f"""
            change_box all triclinic
            timestep 1.0
            fix shear all deform 1 xy erate {gdot} remap v
            fix flow all spg/overdamped shear yes
            """)
        for _ in range(chunks):
            lmp.command("run 25 post no")
            out.append(state(lmp))
    finally:
        lmp.close()
    return out


@pytest.mark.parametrize(("y_edge", "crosses"), [(0.05, False), (0.7, True)],
                         ids=["straddling", "crossing"])
def test_pair_across_y_boundary_moves_as_in_bulk(tmp_path: Path, y_edge: float,
                                                 crosses: bool) -> None:
    """A contact at the y boundary evolves exactly as the same contact mid-box.

    Under Lees-Edwards conditions only relative positions and velocities matter: the
    image across y carries the streaming velocity gdot Ly, so the drag and the motion must
    not see the boundary, whether the contact straddles it from the start or a sphere crosses
    it later, and while the box flips.
    """
    chunks, gdot = 24, 5e-3
    bulk = sheared_pair_history(pair_across(6.0, tmp_path, "bulk.data"), chunks, gdot)
    edge = sheared_pair_history(pair_across(y_edge, tmp_path, "edge.data"), chunks, gdot)
    crossed = False
    for b, e in zip(bulk, edge, strict=True):
        d_bulk = minimum_image(b.x[0] - b.x[1], b.box)
        d_edge = minimum_image(e.x[0] - e.x[1], e.box)
        np.testing.assert_allclose(d_edge, d_bulk, rtol=0.0, atol=1e-10)
        np.testing.assert_allclose(e.f, b.f, rtol=0.0, atol=1e-10 * np.abs(b.f).max())
        crossed |= bool(np.any(e.image[:, 1] != edge[0].image[:, 1]))
    assert crossed == crosses  # a sphere of the edge pair went through the y boundary
    straddles = minimum_image(edge[0].x[0] - edge[0].x[1], edge[0].box)
    assert crosses or abs(straddles[1]) < abs(edge[0].x[0, 1] - edge[0].x[1, 1])
    assert np.sum(np.diff([b.box.tilts[0] for b in bulk]) < 0.0) >= 1  # and the box flipped
    # the pair did move apart and rotate with the flow
    d0 = minimum_image(bulk[0].x[0] - bulk[0].x[1], bulk[0].box)
    d1 = minimum_image(bulk[-1].x[0] - bulk[-1].x[1], bulk[-1].box)
    assert np.linalg.norm(d1) > np.linalg.norm(d0) + 1e-3
    assert np.degrees(np.arccos(d0 @ d1 / np.linalg.norm(d0) / np.linalg.norm(d1))) > 1.0


def relax_pair(tmp_path: Path, law: Law, dt: float, steps: int, chunk: int) -> NDArray:
    """Separation r(t) of a compressed pair relaxing without shear, every ``chunk`` steps."""
    radii = np.array([1.0, 0.8])
    rc = radii.prod() / radii.sum()
    r0 = radii.sum() - 0.3 * rc
    x = np.array([[10.0, 10.0, 10.0], [10.0 + r0, 10.0, 10.0]])
    path = write_data(tmp_path / "relax.data", Box(np.zeros(3), np.full(3, 20.0)), x, radii)
    lmp = open_lammps()
    out = [r0]
    try:
        start(lmp, path, law.pair_style)
        lmp.commands_string(f"timestep {float(dt)!r}\nfix flow all spg/overdamped")
        for _ in range(steps // chunk):
            lmp.command(f"run {chunk} post no")
            s = state(lmp)
            out.append(np.linalg.norm(s.x[1] - s.x[0]))
    finally:
        lmp.close()
    return np.array(out)


@pytest.mark.parametrize("law", [HERTZ, Law("power", 5.0), Law("piecewise")],
                         ids=lambda law: law.pair_style)
def test_pair_relaxes_along_the_ode_solution(tmp_path: Path, law: Law) -> None:
    """The separation follows dr/dt = 2 M F(r) (each sphere moves by M f).

    LAMMPS's trajectory is the forward-Euler solution of that ODE to round-off, and converges
    to the exact solution (scipy, tight tolerances) at first order: halving dt halves the error.
    """
    radii = np.array([1.0, 0.8])
    rc = radii.prod() / radii.sum()
    m = mobility(radii.mean())

    def rate(_t: float, r: NDArray) -> NDArray:
        eps = np.maximum((radii.sum() - r) / rc, 0.0)
        return 2.0 * m * law.force(eps, rc)

    eps0 = 0.3
    k0 = float(law.stiffness(eps0, rc))
    f0 = float(law.force(eps0, rc))
    t_end = 2.0 * eps0 * rc / (2.0 * m * f0)  # twice the initial relaxation time
    dt = 0.05 / (2.0 * m * k0)
    steps = 20 * int(np.ceil(t_end / dt / 20))
    errors = []
    for refine in (1, 2):
        h, n = dt / refine, steps * refine
        r = relax_pair(tmp_path, law, h, n, chunk=n // 20)
        times = np.arange(21) * (n // 20) * h
        # forward Euler of the ODE, in numpy
        euler = [r[0]]
        value = np.array([r[0]])
        for k in range(n):
            value = value + h * rate(0.0, value)
            if (k + 1) % (n // 20) == 0:
                euler.append(value[0])
        np.testing.assert_allclose(r, euler, rtol=0.0, atol=1e-10 * eps0 * rc)
        exact = solve_ivp(rate, (0.0, times[-1]), [r[0]], t_eval=times, method="LSODA",
                          rtol=1e-12, atol=1e-14).y[0]
        errors.append(np.abs(r - exact).max())
    overlap_change = exact[0] - exact[-1]
    assert overlap_change < 0.0 and abs(overlap_change) > 0.3 * eps0 * rc
    assert errors[0] < 0.05 * abs(overlap_change)
    assert 1.8 < errors[0] / errors[1] < 2.2


@pytest.mark.slow
def test_halving_the_time_step_keeps_the_steady_stress(packing) -> None:
    """Steady shear of a jammed Hertz packing: sigma_xy changes by < 1% when dt is halved.

    N = 250 at phi = 0.8, eta_s gdot / E* = 1e-3, averaged over strain 2 ... 8 (start-up
    transients last 1-2 strain units). dt = 10 gives 0.01 strain per step and is well inside
    the stability bound (about 200 here). At rates of 1e-4 and below the flow is a chaotic
    sequence of plastic events: two runs of any two time steps then differ by a few percent
    over tens of strain units for statistical reasons alone, so that rate cannot resolve a
    1% criterion in a test of this size.
    """
    pack = packing(250, seed=1)
    gdot, strain, transient = 1e-3, 8.0, 2.0
    results = []
    for dt in (10.0, 5.0):
        steps = int(round(strain / (gdot * dt)))
        skip = int(round(transient / (gdot * dt)))
        lmp = open_lammps()
        try:
            start(lmp, pack.datafile)
            lmp.commands_string(f"""
                change_box all triclinic
                timestep {dt}
                fix shear all deform 1 xy erate {gdot} remap v
                fix flow all spg/overdamped shear yes
                variable sxy equal -c_press[4]
                variable n1 equal -(c_press[1]-c_press[2])
                fix avg all ave/time 1 {steps - skip} {steps} v_sxy v_n1 start {skip}
                thermo {steps}
                run {steps}
                """)
            bound = lmp.extract_fix("flow", 0, 0) / 0.5  # f_ID is 0.5 x the bound
            results.append((lmp.extract_fix("avg", 0, 1, 0), lmp.extract_fix("avg", 0, 1, 1)))
        finally:
            lmp.close()
        assert dt < 0.2 * bound
    (sxy1, n1_1), (sxy2, n1_2) = results
    assert sxy1 > 0.0 and n1_1 > 0.0
    assert abs(sxy2 - sxy1) < 0.01 * sxy1
    assert abs(n1_2 - n1_1) < 0.02 * n1_1


def test_halving_the_auto_time_step_keeps_the_startup_stress(packing) -> None:
    """At a low rate, where the stability bound sets dt, halving it keeps the stress curve.

    Start-up shear of the jammed packing at eta_s gdot / E* = 1e-6 with dt = f_ID (0.5 x the
    stiffness bound) and f_ID / 2: from the same start, before plastic events make the two
    runs part, sigma_xy(gamma) averaged over gamma = 0.02 ... 0.05 agrees to 1%.
    """
    pack = packing(250, seed=1)
    gdot, strain = 1e-6, 0.05
    curves = []
    for divide in (1.0, 2.0):
        lmp = open_lammps()
        try:
            start(lmp, pack.datafile)
            lmp.commands_string("change_box all triclinic\nfix flow all spg/overdamped\nrun 0")
            dt = lmp.extract_fix("flow", 0, 0) / divide
            steps = int(round(strain / (gdot * dt)))
            lmp.commands_string(f"""
                unfix flow
                timestep {dt!r}
                fix shear all deform 1 xy erate {gdot} remap v
                fix flow all spg/overdamped shear yes
                """)
            curve = []
            for _ in range(steps // 10):
                lmp.command("run 10 post no")
                curve.append((lmp.extract_global("ntimestep") * dt * gdot,
                              -lmp.numpy.extract_compute("press", 0, 1)[3]))
            curves.append(np.array(curve))
        finally:
            lmp.close()
    window = np.linspace(0.02, 0.05, 31)
    coarse, fine = (np.interp(window, c[:, 0], c[:, 1]).mean() for c in curves)
    assert coarse > 0.0
    assert abs(fine - coarse) < 0.01 * coarse
