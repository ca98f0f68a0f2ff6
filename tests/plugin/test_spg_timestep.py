"""The automatic time step of fix spg/overdamped and the stability of explicit Euler at it.

Forward Euler on dx/dt = -M grad U is stable for dt < 2 / (M lambda_max), lambda_max the
largest eigenvalue of the Hessian. `bound lanczos` (the default) estimates lambda_max by
Lanczos iterations (top Ritz value plus its residual, at most the Gershgorin bound):
f_ID = safety 2 / (M lambda_est). `bound gershgorin`: f_ID = safety / (M max_a sum_b k_ab)
with k_ab = max(df/dh, f/r), the norm of the contact's Hessian block; by Gershgorin,
2 max_a sum_b k_ab bounds lambda_max, so that bound is stable for safety <= 1 but about 4x
below the limit in jammed packings.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from spg_lammps import energy, evaluate, set_positions, start, state
from spg_reference import HERTZ, Contacts, Law, find_contacts, mobility

from analysis.lammps_plugin import open_lammps


def stiffness_sums(c: Contacts, law: Law, n: int) -> NDArray:
    """sum_b max(df/dh, f/r) for each atom, shape (n,)."""
    k = np.maximum(law.stiffness(c.eps, c.rc), law.force(c.eps, c.rc) / c.r)
    out = np.zeros(n)
    np.add.at(out, c.i, k)
    np.add.at(out, c.j, k)
    return out


def hessian(c: Contacts, law: Law, n: int) -> NDArray:
    """Hessian of the elastic energy, shape (3n, 3n).

    Contact block K = (df/dh) n n^T - (f/r) (I - n n^T); H_aa += K, H_bb += K, H_ab -= K.
    """
    nn = np.einsum("pk,pl->pkl", c.normal, c.normal)
    kn = law.stiffness(c.eps, c.rc)[:, None, None]
    kt = (law.force(c.eps, c.rc) / c.r)[:, None, None]
    blocks = kn * nn - kt * (np.eye(3)[None] - nn)
    h = np.zeros((n, 3, n, 3))
    for p in range(len(c.i)):
        a, b = c.i[p], c.j[p]
        h[a, :, a, :] += blocks[p]
        h[b, :, b, :] += blocks[p]
        h[a, :, b, :] -= blocks[p]
        h[b, :, a, :] -= blocks[p]
    return h.reshape(3 * n, 3 * n)


@pytest.mark.parametrize(
    ("law", "options"),
    [(HERTZ, ""), (Law("power", 5.0), "safety 0.3"), (Law("piecewise"), "fphi 0.02 eta 2.0"),
     (Law("power", 2.5), "radius 1.3 safety 1.0")],
    ids=["hertz", "quintic", "piecewise", "generic"],
)
def test_auto_time_step_equals_gershgorin_bound(packing, law: Law, options: str) -> None:
    """With bound gershgorin, f_ID and the automatic time step equal safety / (M max sum k)."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    words = dict(zip(options.split()[::2], map(float, options.split()[1::2]), strict=True))
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, law.pair_style)
        lmp.command(f"fix flow all spg/overdamped bound gershgorin {options}")
        evaluate(lmp)
        s = state(lmp)
        scalar = lmp.extract_fix("flow", 0, 0)
        dt = lmp.extract_global("dt")
    finally:
        lmp.close()
    m = mobility(words.get("radius", s.radius.mean()), words.get("eta", 1.0),
                 words.get("fphi", 0.01))
    c = find_contacts(s.x, s.radius, s.box)
    expected = words.get("safety", 0.5) / (m * stiffness_sums(c, law, pack.n).max())
    assert scalar == pytest.approx(expected, rel=1e-12)
    assert dt == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("law", "options", "newton"),
    [(HERTZ, "", True), (Law("power", 5.0), "safety 0.3", True),
     (Law("piecewise"), "fphi 0.02 eta 2.0", False), (Law("power", 2.5), "radius 1.3", True),
     (Law("power", 3.0), "safety 1.0", False)],
    ids=["hertz", "quintic", "piecewise-newton-off", "generic", "cubic-newton-off"],
)
def test_lanczos_time_step_is_just_below_the_exact_limit(packing, law: Law, options: str,
                                                        newton: bool) -> None:
    """bound lanczos: f_ID = safety 2 / (M lambda_est), lambda_max <= lambda_est <= 1.05 lambda_max.

    lambda_max from numpy's eigvalsh of the Hessian of a tilted packing (images across all
    three tilted boundaries); also the automatic time step with no timestep command.
    """
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    words = dict(zip(options.split()[::2], map(float, options.split()[1::2]), strict=True))
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, law.pair_style, newton=newton)
        lmp.command(f"fix flow all spg/overdamped {options}")
        evaluate(lmp)
        s = state(lmp)
        scalar = lmp.extract_fix("flow", 0, 0)
        dt = lmp.extract_global("dt")
    finally:
        lmp.close()
    m = mobility(words.get("radius", s.radius.mean()), words.get("eta", 1.0),
                 words.get("fphi", 0.01))
    c = find_contacts(s.x, s.radius, s.box)
    lam = np.linalg.eigvalsh(hessian(c, law, pack.n))[-1]
    safety = words.get("safety", 0.5)
    lam_est = safety * 2.0 / (m * scalar)
    assert lam <= lam_est * (1.0 + 1e-10)
    assert lam_est <= 1.05 * lam
    assert dt == pytest.approx(scalar, rel=1e-12)


def test_auto_time_step_under_shear_keeps_the_rate(packing) -> None:
    """With fix deform and no timestep, the chosen dt still shears at the requested rate."""
    pack = packing(250, seed=4)
    gdot, steps = 1e-5, 20
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile)
        lmp.commands_string(f"""
            change_box all triclinic
            fix shear all deform 1 xy erate {gdot} remap v
            fix flow all spg/overdamped shear yes
            run {steps}
            """)
        dt = lmp.extract_global("dt")
        box = state(lmp).box
    finally:
        lmp.close()
    assert dt > 10.0  # the stiffness bound, not LAMMPS's default 0.005
    assert box.tilts[0] == pytest.approx(gdot * box.lengths[1] * steps * dt, rel=1e-12)


@pytest.mark.parametrize(("bound", "lowest"), [("lanczos", 0.95), ("gershgorin", 0.25)])
def test_euler_is_stable_at_the_bound_and_not_far_beyond(packing, rng, bound: str,
                                                         lowest: float) -> None:
    """At safety 1 relaxation is monotone; above 2 / (M lambda_max) it goes unstable.

    The bound must be a true one (below the exact limit 2 / (M lambda_max) from the Hessian)
    and not too conservative (within 5% of it for Lanczos, a factor 4 for Gershgorin).
    """
    pack = packing(250, seed=5, maxiter=5000)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile)
        lmp.command(f"fix flow all spg/overdamped safety 1.0 bound {bound}")
        evaluate(lmp)
        s = state(lmp)
        dt_auto = lmp.extract_fix("flow", 0, 0)
    finally:
        lmp.close()
    c = find_contacts(s.x, s.radius, s.box)
    m = mobility(s.radius.mean())
    lam = np.linalg.eigvalsh(hessian(c, HERTZ, pack.n))[-1]
    dt_exact = 2.0 / (m * lam)
    assert lowest * dt_exact < dt_auto <= dt_exact

    x_kicked = s.x + rng.normal(scale=1e-3, size=s.x.shape)
    for dt, stable in ((dt_auto, True), (1.5 * dt_exact, False)):
        lmp = open_lammps()
        try:
            start(lmp, pack.datafile)
            set_positions(lmp, x_kicked)
            lmp.commands_string(f"timestep {float(dt)!r}\nfix flow all spg/overdamped")
            evaluate(lmp)
            energies = [energy(lmp)]
            for _ in range(30):
                lmp.command("run 5 post no")
                energies.append(energy(lmp))
        finally:
            lmp.close()
        if stable:
            assert np.all(np.diff(energies) <= 1e-14 * energies[0])
        else:
            # the stiffest mode grows until the contacts soften: the energy rises for good
            assert max(energies) > 3.0 * energies[0]
            assert energies[-1] > 2.0 * energies[0]


@pytest.mark.parametrize("bound", ["gershgorin", "lanczos"])
def test_bound_after_sheared_steps_sees_the_current_configuration(packing, bound: str) -> None:
    """f_ID read between runs of a sheared system equals the bound of the state then.

    f_ID is evaluated on demand from owned and ghost atoms, so this also checks that ghost
    positions are consistent with the owned ones and the box after the affine step.
    """
    pack = packing(250, tilts=(0.0, 0.0, 0.0), seed=7, maxiter=60)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile)
        lmp.commands_string(f"""
            change_box all triclinic
            timestep 20.0
            fix shear all deform 1 xy erate 2e-3 remap v
            fix flow all spg/overdamped shear yes bound {bound}
            run 30
            """)
        s = state(lmp)
        scalar = lmp.extract_fix("flow", 0, 0)
    finally:
        lmp.close()
    assert s.box.tilts[0] != 0.0
    c = find_contacts(s.x, s.radius, s.box)
    m = mobility(s.radius.mean())
    if bound == "gershgorin":
        expected = 0.5 / (m * stiffness_sums(c, HERTZ, pack.n).max())
        assert scalar == pytest.approx(expected, rel=1e-10)
    else:
        exact = 0.5 * 2.0 / (m * np.linalg.eigvalsh(hessian(c, HERTZ, pack.n))[-1])
        assert 0.95 * exact < scalar <= exact * (1.0 + 1e-10)


def test_bound_is_recomputed_after_a_change_between_runs(packing) -> None:
    """f_ID is kept for the rest of a time step, but a `run 0` after moving atoms renews it."""
    pack = packing(250, seed=8, maxiter=60)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile)
        lmp.command("fix flow all spg/overdamped")
        evaluate(lmp)
        before = lmp.extract_fix("flow", 0, 0)
        assert lmp.extract_fix("flow", 0, 0) == before
        lmp.command("change_box all x scale 0.97 y scale 0.97 z scale 0.97 remap")
        evaluate(lmp)
        after = lmp.extract_fix("flow", 0, 0)
    finally:
        lmp.close()
    assert after < 0.95 * before  # compressed: stiffer contacts, smaller stable step
