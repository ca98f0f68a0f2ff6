"""What the pair style exposes to computes: single() through `compute pair/local`, and the
contact statistics of `compute pair spg` (c_ID = energy, c_ID[1] = contacts, c_ID[2] = sum eps).
"""

from __future__ import annotations

import numpy as np
import pytest
from spg_lammps import energy, evaluate, start, state
from spg_reference import ALL_LAWS, Law, find_contacts

from analysis.lammps_plugin import open_lammps


@pytest.mark.parametrize("law", ALL_LAWS, ids=lambda law: law.pair_style)
def test_single_equals_formula(packing, law: Law) -> None:
    """Per contact, pair/local's energy, force and force vector equal the formula to 1e-12."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, law.pair_style)
        lmp.commands_string("""
            compute pl all pair/local dist eng force fx fy fz cutoff radius
            compute pp all property/local patom1 patom2 cutoff radius
            """)
        evaluate(lmp)
        s = state(lmp)
        local = np.array(lmp.numpy.extract_compute("pl", 2, 2), dtype=float).copy()
        ids = np.array(lmp.numpy.extract_compute("pp", 2, 2), dtype=int).copy()
        total = energy(lmp)
    finally:
        lmp.close()
    ref = find_contacts(s.x, s.radius, s.box)
    assert len(local) == len(ref.r) > 500
    dist, eng, force, fvec = local[:, 0], local[:, 1], local[:, 2], local[:, 3:6]
    a, b = ids[:, 0] - 1, ids[:, 1] - 1
    rc = s.radius[a] * s.radius[b] / (s.radius[a] + s.radius[b])
    eps = (s.radius[a] + s.radius[b] - dist) / rc
    np.testing.assert_allclose(eng, law.energy(eps, rc), rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(force, law.force(eps, rc), rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(np.linalg.norm(fvec, axis=1), force, rtol=1e-12)
    # the same set of contacts as the numpy search (matched by distance)
    np.testing.assert_allclose(np.sort(dist), np.sort(ref.r), rtol=1e-13)
    # single() and compute() agree on the total energy
    assert eng.sum() == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("newton", [True, False], ids=["newton-on", "newton-off"])
@pytest.mark.parametrize("law", [Law("power", 3.0), Law("piecewise")],
                         ids=lambda law: law.pair_style)
def test_contact_statistics(packing, law: Law, newton: bool) -> None:
    """c_ID[1] counts the contacts and c_ID[2] sums their overlaps, each pair once."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, f"{law.pair_style} mu 0.1", newton=newton)
        lmp.commands_string("""
            compute cp all pair spg
            thermo_style custom step c_epot c_cp c_cp[1] c_cp[2]
            """)
        evaluate(lmp)
        s = state(lmp)
        scalar = lmp.extract_compute("cp", 0, 0)
        count, sum_eps = np.array(lmp.numpy.extract_compute("cp", 0, 1), dtype=float)
        total = energy(lmp)
    finally:
        lmp.close()
    ref = find_contacts(s.x, s.radius, s.box)
    assert count == len(ref.eps)
    assert sum_eps == pytest.approx(ref.eps.sum(), rel=1e-12)
    assert scalar == pytest.approx(total, rel=1e-12)
    assert scalar == pytest.approx(law.energy(ref.eps, ref.rc).sum(), rel=1e-12)
