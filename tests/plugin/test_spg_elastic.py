"""compute spg/elastic: the full elastic Hessian, the affine force response, the affine and
relaxed elastic constants, and the lowest eigenvalue of the Hessian.

Each quantity is checked against an independent reference: the Hessian product H v against
central differences of LAMMPS's forces along v; the affine force response Xi_a against
central differences of the forces under `change_box ... remap`; the affine constants against
second differences of the energy under the same box deformations; the relaxed (linear-
response) constants of an FCC crystal against their values derived by hand from the contact
law, and those of a random packing against central differences of the stress relaxed by
`minimize` at strains of +-1e-5; lambda_min against numpy's eigenvalues of the Hessian
assembled from ``spg_reference`` and against the energy's curvature along its eigenvector, in
a compressed simple cubic crystal (a force-balanced saddle) that a push along that
eigenvector turns into a stable packing; and one against two MPI ranks.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import (
    State,
    energy,
    evaluate,
    run_lmp,
    set_positions,
    set_velocities,
    start,
    state,
    virial,
)
from spg_reference import EPS1, EPS2, HERTZ, Box, Contacts, Law, find_contacts, write_data

from analysis import elastic
from analysis.lammps_plugin import open_lammps

PIECEWISE = Law("piecewise")


def per_atom(lmp, compute_id: str, columns: slice) -> NDArray:
    """Columns of the compute's per-atom array in atom-id order (serial runs)."""
    n = lmp.extract_global("nlocal")
    order = np.argsort(lmp.numpy.extract_atom("id")[:n])
    array = np.array(lmp.numpy.extract_compute(compute_id, 1, 2), dtype=float)[:n]
    return array[order][:, columns].copy()


def hessian(c: Contacts, law: Law, n: int, tangential: bool = True) -> NDArray:
    """The (3n, 3n) Hessian of the pair energy, from the numpy law of ``spg_reference``.

    Per contact the block B = (df/dh) n n^T - (f/r) (I - n n^T) (docs/model.md: the force on
    a is f(h) n, h = Ra + Rb - r), added at (a, a) and (b, b), subtracted at (a, b), (b, a);
    without its second (tangential, pre-stress) term if not ``tangential``.
    """
    nn = np.einsum("pk,pl->pkl", c.normal, c.normal)
    kn = law.stiffness(c.eps, c.rc)[:, None, None]
    kt = (law.force(c.eps, c.rc) / c.r)[:, None, None] if tangential else 0.0
    blocks = kn * nn - kt * (np.eye(3)[None] - nn)
    out = np.zeros((n, n, 3, 3))
    np.add.at(out, (c.i, c.i), blocks)
    np.add.at(out, (c.j, c.j), blocks)
    np.add.at(out, (c.i, c.j), -blocks)
    np.add.at(out, (c.j, c.i), -blocks)
    return out.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)


def lowest_eigenvalue(h: NDArray, free: NDArray) -> float:
    """Lowest eigenvalue of h restricted to the atoms ``free`` with their three uniform
    translations projected out (an orthonormal basis of the complement, by QR)."""
    dof = np.repeat(free, 3)
    sub = h[np.ix_(dof, dof)]
    m = int(free.sum())
    translations = np.zeros((3 * m, 3))
    for k in range(3):
        translations[k::3, k] = 1.0
    basis = np.linalg.qr(np.hstack([translations, np.eye(3 * m)]))[0][:, 3:3 * m]
    return float(np.linalg.eigvalsh(basis.T @ sub @ basis)[0])


def deform(lmp, reference: State, f: NDArray) -> None:
    """Box and positions of ``reference`` deformed by x -> lo + F (x - lo), H -> F H.

    F is upper triangular (the box stays a LAMMPS box); the box must be triclinic if F has
    off-diagonal entries. Forces are not recomputed (call `run 0` or `minimize`).
    """
    box = reference.box
    h = f @ box.h
    lo, hi = box.lo, box.lo + np.diag(h)
    bounds = " ".join(f"{name} final {float(lo[k])!r} {float(hi[k])!r}"
                      for k, name in enumerate("xyz"))
    tilts = " ".join(f"{name} final {float(h[i, j])!r}"
                     for name, (i, j) in (("xy", (0, 1)), ("xz", (0, 2)), ("yz", (1, 2))))
    lmp.command(f"change_box all {bounds} {tilts} units box")
    set_positions(lmp, box.lo + (reference.x - box.lo) @ f.T)


def mode(a: int) -> NDArray:
    """E_a = e_i e_j^T of Voigt mode a (xx yy zz yz xz xy)."""
    e = np.zeros((3, 3))
    e[elastic.MODES[a]] = 1.0
    return e


def stress(lmp) -> NDArray:
    """Cauchy stress sigma = -P of the last evaluation, Voigt order (xx yy zz yz xz xy)."""
    p = virial(lmp)  # xx yy zz xy xz yz
    return -p[[0, 1, 2, 5, 4, 3]]


@pytest.mark.parametrize("law", [HERTZ, PIECEWISE], ids=lambda law: law.pair_style)
def test_hessian_product_matches_force_differences(packing, rng: np.random.Generator,
                                                   law: Law) -> None:
    """H v (keyword product) is the central difference -(f(x + h v) - f(x - h v)) / 2h.

    N = 64 at phi = 0.8 (the piecewise law's overlaps reach all three pieces), random v,
    h = 1e-6: every contact's overlap stays at least 10 h |v| away from 0 and the joints of
    the law, where the stiffness is not smooth. Agreement to 1e-6 of max |H v| (measured
    5e-10 for both laws); H without its tangential pre-stress term -(f/r) (I - n n^T) differs
    by 12% (Hertz) and 6% (piecewise) of max |H v|.
    """
    pack = packing(64, seed=3)
    v = rng.normal(size=(pack.n, 3))
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, law.pair_style)
        evaluate(lmp)
        s0 = state(lmp)
        set_velocities(lmp, v)
        lmp.commands_string("""
            variable ux atom vx
            variable uy atom vy
            variable uz atom vz
            compute el all spg/elastic eigen no product v_ux v_uy v_uz
            run 0 post no
            """)
        hv = per_atom(lmp, "el", slice(39, 42))
        step = 1e-6
        forces = []
        for sign in (1.0, -1.0):
            set_positions(lmp, s0.x + sign * step * v)
            evaluate(lmp)
            forces.append(state(lmp).f)
    finally:
        lmp.close()
    difference = -(forces[0] - forces[1]) / (2.0 * step)
    c = find_contacts(s0.x, s0.radius, s0.box)
    moved = step * np.linalg.norm(v[c.i] - v[c.j], axis=1) / c.rc  # bound on |d eps|
    for joint in (0.0, EPS1, EPS2):
        assert np.all(np.abs(c.eps - joint) > 10.0 * moved)
    if law == PIECEWISE:
        assert np.any(c.eps < EPS1) and np.any((c.eps > EPS1) & (c.eps < EPS2))
        assert np.any(c.eps > EPS2)
    scale = np.abs(difference).max()
    error = np.abs(hv - difference).max() / scale
    assert error < 1e-6, error
    # the same product from the numpy Hessian, and without its tangential part
    h = hessian(c, law, pack.n)
    np.testing.assert_allclose(hv.ravel(), h @ v.ravel(), rtol=0.0, atol=1e-12 * scale)
    normal_only = hessian(c, law, pack.n, tangential=False) @ v.ravel()
    assert np.abs(normal_only - difference.ravel()).max() > 1e-2 * scale


def test_affine_force_response_matches_strain_differences(packing) -> None:
    """Xi_a = -df/d eps_a for the six modes, against `change_box ... remap` at +-1e-6.

    The modes of an orthogonal box: `x scale 1+e` (xx, likewise y, z) and the tilts `yz delta
    e lz`, `xz delta e lz`, `xy delta e ly`, each undone before the next. Agreement to 1e-6 of
    max |Xi_a| per mode (measured at most 6e-9).
    """
    pack = packing(64, seed=3)
    e = 1e-6
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        lmp.commands_string("change_box all triclinic\ncompute el all spg/elastic eigen no\n"
                            "run 0 post no")
        xi = per_atom(lmp, "el", slice(3, 21)).reshape(pack.n, 6, 3)
        lengths = state(lmp).box.lengths
        errors = []
        for a, (i, j) in enumerate(elastic.MODES):
            forces = []
            for sign in (1.0, -1.0):
                if i == j:
                    scale = 1.0 + sign * e
                    there = f"change_box all {'xyz'[i]} scale {scale!r} remap"
                    back = f"change_box all {'xyz'[i]} scale {1.0 / scale!r} remap"
                else:
                    tilt = {(1, 2): "yz", (0, 2): "xz", (0, 1): "xy"}[(i, j)]
                    delta = float(sign * e * lengths[j])
                    there = f"change_box all {tilt} delta {delta!r} remap"
                    back = f"change_box all {tilt} delta {-delta!r} remap"
                lmp.command(there)
                evaluate(lmp)
                forces.append(state(lmp).f)
                lmp.command(back)
            difference = -(forces[0] - forces[1]) / (2.0 * e)
            errors.append(np.abs(xi[:, a] - difference).max() / np.abs(difference).max())
    finally:
        lmp.close()
    assert max(errors) < 1e-6, errors


def test_affine_constants_are_energy_second_derivatives(packing) -> None:
    """C^aff_ab = (1/V) d^2 U / d eps_a d eps_b for x -> (I + eps_a E_a + eps_b E_b) x.

    Second differences of LAMMPS's energy at +-1e-5 (four points for a != b), all 21 entries,
    to 1e-5 of max |C^aff| (measured 8e-8); the simple shear's C^aff_66 is d sigma_xy / d gamma
    of the affinely sheared stress to 1e-6 (measured 1e-9; pre-stress included: without it,
    C^aff_66 would be off by sigma_yy, 24% here), and the compute's stress is the virial's, -P
    (measured 4e-16).
    """
    pack = packing(64, seed=3)
    e = 1e-5
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        lmp.commands_string("change_box all triclinic")
        result = elastic.elastic_constants(lmp, eigen=False)
        s0 = state(lmp)
        sigma0 = stress(lmp)
        volume = s0.box.volume

        def u(d: NDArray) -> float:
            deform(lmp, s0, np.eye(3) + d)
            evaluate(lmp)
            return energy(lmp)

        u0 = u(np.zeros((3, 3)))
        fd = np.zeros((6, 6))
        for a in range(6):
            fd[a, a] = (u(e * mode(a)) - 2.0 * u0 + u(-e * mode(a))) / (e * e * volume)
            for b in range(a + 1, 6):
                quad = [u(sa * e * mode(a) + sb * e * mode(b)) for sa, sb in
                        ((1, 1), (1, -1), (-1, 1), (-1, -1))]
                fd[a, b] = fd[b, a] = (quad[0] - quad[1] - quad[2] + quad[3]) / (
                    4.0 * e * e * volume)
        shear = []
        for sign in (1.0, -1.0):
            deform(lmp, s0, np.eye(3) + sign * e * mode(5))
            evaluate(lmp)
            shear.append(stress(lmp)[5])
    finally:
        lmp.close()
    scale = np.abs(result.affine).max()
    assert np.abs(fd - result.affine).max() < 1e-5 * scale
    slope = (shear[0] - shear[1]) / (2.0 * e)
    assert slope == pytest.approx(result.affine[5, 5], rel=1e-6)
    assert abs(sigma0[1]) > 0.2 * result.affine[5, 5]  # the pre-stress term matters
    np.testing.assert_allclose(result.stress, sigma0, rtol=0.0, atol=1e-12 * np.abs(sigma0).max())


def fcc(cells: int, nearest: float) -> tuple[Box, NDArray]:
    """An FCC crystal of cells^3 cubic cells with nearest-neighbour distance ``nearest``."""
    a = nearest * np.sqrt(2.0)
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
    cells_at = np.array([[i, j, k] for i in range(cells) for j in range(cells)
                         for k in range(cells)], dtype=float)
    x = ((cells_at[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.25) * a
    return Box(np.zeros(3), np.full(3, cells * a)), x


def test_fcc_crystal_moduli_equal_the_analytic_affine_ones(tmp_path: Path) -> None:
    """An FCC crystal of Hertz spheres (R = 1, nearest neighbours at r = 1.9: eps = 0.2)
    relaxes no more than affinely (every atom is a centre of inversion, so Xi = 0), and its
    constants follow from the contact law by hand.

    With k = df/dh and t = f/r at the contact, lattice constant a = r sqrt(2), per atom 12
    contacts along (+-1, +-1, 0) / sqrt(2) and the permutations, V = a^3 / 4 per atom:

        C11 = 2 (k - t) / a,   C12 = (k + t) / a,   C44 = (k - 3 t) / a,   sigma = -4 t / a,

    the others zero (the Born term 2 (k + t) / a, (k + t) / a, (k + t) / a plus the stress
    terms sigma_jl delta_ik); the stress-strain coefficients give G_iso = (4 k - 16 t) / (5 a)
    and the stretch moduli (k - 7 t) / (2 a). Agreement to 1e-12 (relaxed, which must also equal
    affine to 1e-12 of the largest constant; measured 8e-15); the crystal is stable.
    """
    nearest, cells = 1.9, 3
    box, x = fcc(cells, nearest)
    datafile = write_data(tmp_path / "fcc.data", box, x, np.ones(len(x)))
    lmp = open_lammps()
    try:
        start(lmp, datafile, HERTZ.pair_style)
        result = elastic.elastic_constants(lmp)
    finally:
        lmp.close()
    a = nearest * np.sqrt(2.0)
    rc, eps = 0.5, (2.0 - nearest) / 0.5
    k = 4.0 / 3.0 * 1.5 * np.sqrt(eps) * rc
    t = 4.0 / 3.0 * eps**1.5 * rc**2 / nearest
    expected = np.zeros((6, 6))
    expected[:3, :3] = (k + t) / a
    expected[range(3), range(3)] = 2.0 * (k - t) / a
    expected[range(3, 6), range(3, 6)] = (k - 3.0 * t) / a
    scale = np.abs(expected).max()
    np.testing.assert_allclose(result.affine, expected, rtol=0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(result.relaxed, expected, rtol=0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(result.stress, [-4.0 * t / a] * 3 + [0.0] * 3, rtol=0.0,
                               atol=1e-12 * scale)
    assert result.G_iso == pytest.approx((4.0 * k - 16.0 * t) / (5.0 * a), rel=1e-12)
    np.testing.assert_allclose(result.stretch_moduli, (k - 7.0 * t) / (2.0 * a), rtol=1e-12)
    np.testing.assert_allclose(result.shear_moduli, (k - 3.0 * t) / a, rtol=1e-12)
    assert result.n_contacts == 6 * len(x) and result.n_rattlers == 0
    assert result.stable and result.lambda_min > 0.0


def test_relaxed_moduli_match_relaxed_stress_differences(packing) -> None:
    """The relaxed constants of a random packing are the slopes of its relaxed stress.

    N = 64 Hertz spheres at phi = 0.8, relaxed by conjugate gradients (line search
    forcezero, which reaches forces of 1e-14; the default quadratic one stops at 1e-9 here,
    an error of 4e-4 in the sheared stress's slope) to a force norm of 1e-14, deformed from
    that state by +-1e-5 and relaxed again the same way:

    - simple shear xy (the tilt): d sigma_xy / d gamma = C_66 (``shear_moduli[2]``);
    - volume-preserving stretch of x, F = diag(1 + d, (1 + d)^-1/2, (1 + d)^-1/2): the slope
      of s = sigma_xx - (sigma_yy + sigma_zz) / 2 is e^T B e, B the stress-strain coefficients
      and e = (1, -1/2, -1/2), and (ds/dd - s) / 3 the stretch modulus (the energy's
      curvature, ``stretch_moduli[0]``).

    Agreement to 1e-3 (measured 2e-7, 8e-8 and 8e-8); the affine constants are 2.7x and 2.1x
    these.
    """
    pack = packing(64, seed=3)
    lmp = open_lammps()
    relax = "minimize 0 1e-14 100000 1000000"
    try:
        start(lmp, pack.datafile, HERTZ.pair_style)
        lmp.commands_string(f"change_box all triclinic\nmin_style cg\nmin_modify line forcezero\n"
                            f"{relax}")
        result = elastic.elastic_constants(lmp)
        s0 = state(lmp)
        sigma0 = stress(lmp)
        e = 1e-5
        shear, stretch = [], []
        for sign in (1.0, -1.0):
            deform(lmp, s0, np.eye(3) + sign * e * mode(5))
            lmp.command(relax)
            shear.append(stress(lmp)[5])
            d = sign * e
            deform(lmp, s0, np.diag([1.0 + d, (1.0 + d) ** -0.5, (1.0 + d) ** -0.5]))
            lmp.command(relax)
            sigma = stress(lmp)
            stretch.append(sigma[0] - 0.5 * (sigma[1] + sigma[2]))
    finally:
        lmp.close()
    assert result.stable and result.n_rattlers == 0
    g_shear = (shear[0] - shear[1]) / (2.0 * e)
    assert result.shear_moduli[2] == pytest.approx(g_shear, rel=1e-3)
    slope = (stretch[0] - stretch[1]) / (2.0 * e)
    ev = np.array([1.0, -0.5, -0.5, 0.0, 0.0, 0.0])
    coefficients = elastic.stress_strain_coefficients(result.relaxed, result.stress)
    assert ev @ coefficients @ ev == pytest.approx(slope, rel=1e-3)
    s_0 = sigma0[0] - 0.5 * (sigma0[1] + sigma0[2])
    assert result.stretch_moduli[0] == pytest.approx((slope - s_0) / 3.0, rel=1e-3)
    # the relaxation matters: affine constants are far off
    assert result.affine[5, 5] > 1.2 * g_shear
    assert ev @ elastic.stress_strain_coefficients(result.affine, result.stress) @ ev > 1.2 * slope


def test_unstable_crystal_is_detected_and_a_push_along_its_mode_stabilizes_it(
        tmp_path: Path) -> None:
    """A compressed simple cubic crystal is a force-balanced saddle; pushed along the
    eigenvector of lambda_min and relaxed, it becomes a stable packing.

    3^3 spheres of radius 1 at lattice spacing 1.75 (phi = 0.78, six contacts each): the
    transverse modes along the contact chains have negative stiffness, -(f/r) per contact.
    lambda_min must be negative and equal numpy's lowest eigenvalue of the Hessian assembled
    from ``spg_reference`` (translations projected out) to 1e-7 (measured 5e-15), and the
    energy's curvature along the (unit) eigenvector y, (U(x + s y) + U(x - s y) - 2 U(x)) / s^2
    at s = 1e-3, must be lambda_min to 1e-5 (measured 1e-7). The script's recipe then pushes
    the atoms by 0.3 y (`displace_atoms` with atom-style variables of c_ID[1-3]) and relaxes
    them: the packing found is stable, lambda_min = +0.035 (from -0.40) by the compute and by
    numpy (to 4e-15).
    """
    spacing, cells = 1.75, 3
    grid = (np.arange(cells) + 0.25) * spacing
    x = np.array([[i, j, k] for i in grid for j in grid for k in grid])
    box = Box(np.zeros(3), np.full(3, cells * spacing))
    datafile = write_data(tmp_path / "sc.data", box, x, np.ones(len(x)))
    lmp = open_lammps()
    try:
        start(lmp, datafile, HERTZ.pair_style)
        saddle = elastic.elastic_constants(lmp, compute_id="el")
        s0 = state(lmp)
        y = per_atom(lmp, "el", slice(0, 3))
        free = per_atom(lmp, "el", slice(42, 43))[:, 0] > 0.0
        u0 = energy(lmp)
        s = 1e-3
        curvature = -2.0 * u0
        for sign in (1.0, -1.0):
            set_positions(lmp, s0.x + sign * s * y)
            evaluate(lmp)
            curvature += energy(lmp)
        curvature /= s * s
        set_positions(lmp, s0.x)
        lmp.commands_string("""
            run 0 post no
            variable dx atom 0.3*c_el[1]
            variable dy atom 0.3*c_el[2]
            variable dz atom 0.3*c_el[3]
            displace_atoms all move v_dx v_dy v_dz
            min_style cg
            minimize 0 1e-13 10000 100000
            """)
        relaxed = elastic.elastic_constants(lmp)
        s1 = state(lmp)
    finally:
        lmp.close()
    assert np.abs(s0.f).max() < 1e-12  # a stationary point
    assert saddle.lambda_min < 0.0 and not saddle.stable
    assert free.all() and saddle.n_rattlers == 0
    h0 = hessian(find_contacts(s0.x, s0.radius, s0.box), HERTZ, len(x))
    assert saddle.lambda_min == pytest.approx(lowest_eigenvalue(h0, free), rel=1e-7)
    assert np.linalg.norm(y) == pytest.approx(1.0, rel=1e-12)
    assert curvature == pytest.approx(saddle.lambda_min, rel=1e-5)
    assert relaxed.stable and relaxed.lambda_min > 0.0
    h1 = hessian(find_contacts(s1.x, s1.radius, s1.box), HERTZ, len(x))
    free1 = np.ones(len(x), dtype=bool)
    assert relaxed.n_rattlers == 0
    assert relaxed.lambda_min == pytest.approx(lowest_eigenvalue(h1, free1), rel=1e-7)


SCRIPT = """
units lj
atom_style sphere
atom_modify map array
boundary p p p
newton {newton}
read_data {datafile}
pair_style spg power 1.5
pair_coeff * *
neighbor 0.3 bin
compute el all spg/elastic
thermo_style custom step c_el[73]
run 0
print "{values}" file vector.txt screen no
write_dump all custom atoms.dump id c_el[1] c_el[2] c_el[3] c_el[4] c_el[5] c_el[6] &
c_el[22] c_el[23] c_el[24] c_el[43] modify sort id format float %.17g
"""


@pytest.mark.parametrize("newton", ["on", "off"])
def test_two_ranks_reproduce_one(packing, tmp_path: Path, newton: str) -> None:
    """1 and 2 MPI ranks (newton on, and off on two ranks) give the same results to 1e-10.

    N = 250 Hertz spheres at phi = 0.8 split between two ranks: the Hessian products need the
    ghosts' vectors and sum their contributions back, the affine sums count each pair once,
    the dot products are reduced over the ranks. Every constant of the vector to 1e-10 of the
    largest (measured 2e-15 with newton on, 8e-16 off), lambda_min and its residual tolerance
    to 1e-10 relative (measured 7e-16, 1e-14), the iteration counts equal, and the per-atom
    eigenvector, Xi_xx and non-affine displacement to 1e-10 of their largest values (measured
    3e-15, 2e-14).
    """
    pack = packing(250, seed=1)
    values = " ".join(f"$(c_el[{k}]:%.17g)" for k in range(1, elastic.SIZE + 1))
    out = {}
    for ranks, nt in ((1, "on"), (2, newton)):
        folder = tmp_path / f"ranks{ranks}"
        folder.mkdir()
        script = folder / "in.elastic"
        script.write_text(SCRIPT.format(newton=nt, datafile=pack.datafile, values=values))
        run_lmp(script, ranks=ranks, timeout=120.0)
        out[ranks] = (np.loadtxt(folder / "vector.txt"),
                      np.loadtxt(folder / "atoms.dump", skiprows=9))
    (v1, a1), (v2, a2) = out[1], out[2]
    assert v1.shape == (elastic.SIZE,)
    constants = slice(0, 72)
    scale = np.abs(v1[constants]).max()
    np.testing.assert_allclose(v2[constants], v1[constants], rtol=0.0, atol=1e-10 * scale)
    for k in (elastic.LAMBDA_MIN, elastic.EIGEN_TOLERANCE, elastic.VOLUME):
        assert v2[k] == pytest.approx(v1[k], rel=1e-10)
    for k in (elastic.EIGEN_ITERATIONS, elastic.SOLVER_ITERATIONS, elastic.RATTLERS,
              elastic.CONTACTS):
        assert v2[k] == v1[k]
    np.testing.assert_allclose(v2[elastic.STRESS], v1[elastic.STRESS], rtol=0.0,
                               atol=1e-10 * np.abs(v1[elastic.STRESS]).max())
    np.testing.assert_array_equal(a2[:, 0], a1[:, 0])
    for cols in (slice(1, 4), slice(4, 7), slice(7, 10)):
        np.testing.assert_allclose(a2[:, cols], a1[:, cols], rtol=0.0,
                                   atol=1e-10 * np.abs(a1[:, cols]).max())
    np.testing.assert_array_equal(a2[:, 10], a1[:, 10])
    assert v1[elastic.LAMBDA_MIN] > 0.0


@pytest.mark.parametrize(("commands", "fragment"), [
    ("compute el all spg/elastic tolerance 0", "tolerance must be in (0, 1), got 0"),
    ("compute el all spg/elastic eigentol 2", "eigentol must be in (0, 1), got 2"),
    ("compute el all spg/elastic rattlers -1", "rattlers must be >= 0, got -1"),
    ("compute el all spg/elastic lanczos yes", "unknown keyword 'lanczos'"),
    ("compute el all spg/elastic product vx vy vz", "atom-style variables v_name, got 'vx'"),
    ("group one id 1\ncompute el one spg/elastic", "the group must be 'all'"),
    ("variable s equal 1.0\ncompute el all spg/elastic product v_s v_s v_s\nrun 0",
     "variable 's' of keyword product is not atom-style"),
], ids=["tolerance", "eigentol", "rattlers", "keyword", "product", "group", "variable"])
def test_keyword_errors(lmp, commands: str, fragment: str) -> None:
    """Bad keywords, a group other than all, or a non-atom variable stop with an error."""
    lmp.commands_string("""
        units lj
        atom_style sphere
        atom_modify map array
        region box block 0 10 0 10 0 10
        create_box 1 box
        create_atoms 1 single 5 5 5
        create_atoms 1 single 6.5 5 5
        pair_style spg power 1.5
        pair_coeff * *
        """)
    with pytest.raises(Exception, match="ERROR") as raised:
        lmp.commands_string(commands)
    assert fragment in str(raised.value), str(raised.value)


def test_requires_pair_spg(lmp) -> None:
    """Without pair_style spg the compute stops at the run's set-up."""
    lmp.commands_string("""
        units lj
        atom_style sphere
        region box block 0 10 0 10 0 10
        create_box 1 box
        create_atoms 1 single 5 5 5
        pair_style zero 2.0
        pair_coeff * *
        compute el all spg/elastic
        """)
    with pytest.raises(Exception, match="requires pair_style spg"):
        lmp.command("run 0")


def test_the_compression_job_makes_an_unstable_packing_stable(tmp_path: Path) -> None:
    """The campaign's compression job (analysis.jobs run_compress) on the simple cubic saddle
    above: its relaxation leaves a force-balanced saddle where it is, the job finds the
    negative eigenvalue, pushes along its mode and relaxes until the packing is stable, says
    so in its log, and writes the stable packing."""
    import subprocess
    import sys

    from analysis.io import read_lammps_data
    from analysis.lammps_plugin import repo_root

    spacing, cells = 1.75, 3
    grid = (np.arange(cells) + 0.25) * spacing
    x = np.array([[i, j, k] for i in grid for j in grid for k in grid])
    box = Box(np.zeros(3), np.full(3, cells * spacing))
    start = write_data(tmp_path / "sc.data", box, x, np.ones(len(x)))
    out = tmp_path / "packing.data"
    inputs = repo_root() / "lammps_inputs"
    result = subprocess.run(
        [sys.executable, "-m", "analysis.launcher", "--log", str(tmp_path / "compress.log"),
         "--describe", "compression test", "compress", "--input", str(inputs / "in.compress"),
         "--var", "inputs", str(inputs), "--var", "data_in", str(start),
         "--var", "law", "power 1.5", "--var", "target", "0.7", "--var", "data_out", str(out),
         "--var", "dphi", "0.02", "--var", "ftol_rel", "1e-7"],
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    log = (tmp_path / "compress.log").read_text()
    assert "compress: unstable packing, lowest Hessian eigenvalue -" in log
    assert "pushed by 0.1 R along its mode and relaxed again" in log
    assert "compress: stable, lowest Hessian eigenvalue " in log
    packing = read_lammps_data(out)
    assert np.abs(packing.positions - x).max() > 1e-3  # moved off the saddle
    lmp = open_lammps()
    try:
        lmp.commands_string(f"""
            units lj
            atom_style sphere
            atom_modify map array
            read_data {out}
            pair_style spg power 1.5
            pair_coeff * *
            """)
        assert elastic.elastic_constants(lmp).stable
    finally:
        lmp.close()
