"""`pair spg power 1.5` is the Hertz model of LAMMPS's own `pair_style granular`.

Granular's Hertz normal force is F = k a delta with contact radius a = sqrt(delta Reff), overlap
delta = Ri + Rj - r and Reff = Ri Rj / (Ri + Rj), i.e. F = k sqrt(Reff) delta^(3/2). The law
(4/3) E* eps^(3/2) Rc^2 of docs/model.md#elastic-forces, with eps = delta / Rc and Rc = Reff, is
the same with k = (4/3) E*.
Damping and tangential coefficients are zero, and all velocities are zero.
"""

from __future__ import annotations

import numpy as np
import pytest
from spg_lammps import evaluate, start, state, virial

from analysis.lammps_plugin import open_lammps


@pytest.mark.parametrize("estar", [1.0, 2.5])
def test_matches_granular_hertz(packing, estar: float) -> None:
    """Per-atom forces and the virial pressure tensor agree to 1e-10 on 1000 spheres.

    The packing is only partly relaxed, so that the net forces are not small differences.
    """
    pack = packing(1000, tilts=(0.1, 0.0, 0.0), maxiter=40)
    results = {}
    for style in ("spg", "granular"):
        lmp = open_lammps()
        try:
            start(lmp, pack.datafile, f"power 1.5 estar {estar}")
            if style == "granular":
                k = 4.0 / 3.0 * estar
                lmp.commands_string(f"""
                    pair_style granular
                    pair_coeff * * hertz {k!r} 0.0 damping velocity &
                        tangential linear_nohistory 0.0 0.0
                    """)
            evaluate(lmp)
            results[style] = (state(lmp).f, virial(lmp))
        finally:
            lmp.close()
    (f_spg, p_spg), (f_gran, p_gran) = results["spg"], results["granular"]
    assert np.abs(f_spg).max() > 0.01 * estar
    scale = np.linalg.norm(f_spg, axis=1)
    assert np.all(np.linalg.norm(f_spg - f_gran, axis=1) <= 1e-10 * scale + 1e-14 * scale.max())
    assert np.abs(p_spg[:3]).min() > 0.0
    np.testing.assert_allclose(p_spg, p_gran, rtol=1e-10, atol=1e-14 * np.abs(p_spg).max())
