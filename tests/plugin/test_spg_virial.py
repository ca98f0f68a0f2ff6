"""The virial pressure tensor is the model's Kirkwood stress, near-field forces included.

The stress: docs/model.md#stress-and-normal-stress-differences.

On a polydisperse packing in a triclinic box, with random velocities, EHD drag and sliding
friction, LAMMPS's `compute pressure NULL virial` must equal P = -sigma = (1/V) sum f_ab
(x_a - x_b) computed in numpy from the positions (minimum images through the tilted box) and
the formulas. P[k, l] carries the force component k and the separation component l, so that
P_xy is the x-force transmitted across planes of constant y: the shear stress of a flow along x
with gradient along y. The near-field forces are not central, so this tensor is not symmetric
and the order of the indices matters.
"""

from __future__ import annotations

import numpy as np
import pytest
from spg_lammps import State, evaluate, set_velocities, start, state, virial
from spg_reference import (
    HERTZ,
    Law,
    atom_forces,
    find_contacts,
    lammps_order,
    pair_forces,
    virial_pressure,
)

from analysis.lammps_plugin import open_lammps

NEAR = {"ehd": True, "mu": 0.1, "eta": 1.0}


@pytest.mark.parametrize("newton", [True, False], ids=["newton-on", "newton-off"])
@pytest.mark.parametrize("law", [HERTZ, Law("piecewise")], ids=lambda law: law.pair_style)
def test_virial_equals_kirkwood_stress(packing, rng, law: Law, newton: bool) -> None:
    """Forces and all six virial components equal the numpy reference to 1e-10."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    v = rng.normal(scale=1e-2, size=(pack.n, 3))
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, f"{law.pair_style} ehd yes mu 0.1", newton=newton)
        lmp.commands_string("""
            compute sa all stress/atom NULL virial
            compute ssum all reduce sum c_sa[*]
            thermo_style custom step c_epot c_press[*] c_ssum[*]
            """)
        set_velocities(lmp, v)
        evaluate(lmp)
        s = state(lmp)
        p_lammps = virial(lmp)
        per_atom_sum = np.array(lmp.numpy.extract_compute("ssum", 0, 1), dtype=float)
    finally:
        lmp.close()
    # the per-atom virials (stress/atom holds -P_i V_i) add up to the global one
    np.testing.assert_allclose(-per_atom_sum / s.box.volume, p_lammps, rtol=1e-10,
                               atol=1e-14 * np.abs(p_lammps).max())
    c = find_contacts(s.x, s.radius, s.box)
    fpair = pair_forces(c, law, v, **NEAR)
    f_ref = atom_forces(c, fpair, pack.n)
    near = fpair - pair_forces(c, law)
    assert np.linalg.norm(near, axis=1).min() > 0.0  # every contact has a near-field force
    scale = np.linalg.norm(f_ref, axis=1)
    assert np.all(np.linalg.norm(s.f - f_ref, axis=1) <= 1e-10 * scale + 1e-14 * scale.max())
    p_ref = virial_pressure(c, fpair, s.box.volume)
    assert np.abs(p_ref - p_ref.T).max() > 1e-3 * np.abs(p_ref).max()  # truly non-symmetric
    np.testing.assert_allclose(
        p_lammps, lammps_order(p_ref), rtol=1e-10, atol=1e-14 * np.abs(p_ref).max()
    )


def sheared_virial(datafile, pair: str, gdot: float):
    """Virial of the affine flow u = gdot (y - ylo) e_x with Lees-Edwards images.

    `fix deform` sets the box rates that shift the ghost velocities only in a run of at least
    one step (from the tilt change over the run, so the step must not be tiny). No atom moves
    during that step, and the forces are those of the box before the step: the tilt changes at
    the end of it. Returns the state with that box, and the virial of the step.
    """
    lmp = open_lammps()
    try:
        start(lmp, datafile, pair)
        lmp.command(f"fix shear all deform 1 xy erate {gdot} remap v")
        s = state(lmp)
        v = np.zeros_like(s.x)
        v[:, 0] = gdot * (s.x[:, 1] - s.box.lo[1])
        set_velocities(lmp, v)
        lmp.commands_string("timestep 0.01\nrun 1 post no")
        after = state(lmp)
        p = virial(lmp)
    finally:
        lmp.close()
    np.testing.assert_allclose(after.x, s.x, rtol=0.0, atol=1e-12)  # wrapped once at set-up
    return State(after.x, after.v, after.f, after.radius, after.image, s.box), p


def test_near_field_stress_dissipates_under_shear(packing) -> None:
    """Under the affine flow u = gdot (y - ylo) e_x the near-field part of sigma_xy is positive.

    With Lees-Edwards images (`fix deform ... remap v`) every relative velocity is gdot d_y e_x,
    so the power dissipated by the drag, -sum f_near . u_ab, must equal sigma_xy^near gdot V:
    the check that P_xy holds sum f_x d_y (and not sum d_x f_y). (The box has yz = 0: with
    yz != 0 the flow of an xy deformation alone is not gdot y e_x across z images.)
    """
    pack = packing(250, tilts=(0.2, 0.1, 0.0), maxiter=60)
    gdot = 1e-3
    s, p_total = sheared_virial(pack.datafile, "power 1.5 ehd yes mu 0.1", gdot)
    _, p_elastic = sheared_virial(pack.datafile, "power 1.5", gdot)
    p_near = p_total - p_elastic
    c = find_contacts(s.x, s.radius, s.box)
    assert np.any(c.image[:, 1] != 0)  # some contacts reach across the y boundary
    rates = np.zeros((3, 3))
    rates[0, 1] = gdot * s.box.lengths[1]
    fpair = pair_forces(c, HERTZ, s.v, edge_rates=rates, **NEAR)
    f_ref = atom_forces(c, fpair, pack.n)
    assert np.abs(s.f - f_ref).max() <= 1e-10 * np.abs(f_ref).max()
    near = fpair - pair_forces(c, HERTZ)
    uab = s.v[c.i] - s.v[c.j] - c.image @ rates.T
    np.testing.assert_allclose(uab[:, 0], gdot * c.d[:, 1], rtol=1e-12, atol=1e-15)
    dissipation = -np.einsum("pk,pk->", near, uab)
    assert dissipation > 0.0
    sigma_xy = -p_near[3]
    assert sigma_xy * gdot * s.box.volume == pytest.approx(dissipation, rel=1e-9)
