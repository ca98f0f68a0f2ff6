"""`pair_style spg` with `neighbor multi`: the same contacts and forces as with `neighbor bin`.

The contact cutoff of spg is the sum of the radii, so the pair sets `finitecutflag`. With
`neighbor multi` and size intervals (`neigh_modify collection/interval`), LAMMPS then sorts the
atoms into collections by their diameter and sets the cutoff of a pair of collections from the
radii of their upper bounds, plus the skin. Older LAMMPS versions asked the pair style for these
cutoffs (`Pair::atom2cut` / `Pair::radii2cut`, zero by default: the cutoff collapsed to the skin
and contacts were missed); the pinned LAMMPS (22 Jul 2025) no longer has these hooks and takes
them from the radii itself. These tests guard the result, whatever LAMMPS does inside.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from spg_lammps import start, state

from analysis.lammps_plugin import open_lammps


def forces_and_contacts(datafile: Path, neighbor: str) -> tuple[np.ndarray, float]:
    """Per-atom forces (atom-id order) and number of contacts, with the given neighbor set-up.

    The atoms are first kicked at random (the same kick in every call): the forces of the relaxed
    packing are at the level of its minimiser's tolerance, those of the kicked one are contact
    forces.
    """
    lmp = open_lammps()
    try:
        start(lmp, datafile, "power 1.5")
        lmp.commands_string(f"""
            displace_atoms all random 0.05 0.05 0.05 4711 units box
            {neighbor}
            compute contacts all pair spg
            thermo_style custom step c_epot c_contacts[1]
            run 0 post no
            """)
        f = state(lmp).f
        contacts = float(lmp.extract_compute("contacts", 0, 1)[0])
    finally:
        lmp.close()
    return f, contacts


@pytest.mark.parametrize(
    "collections",
    [
        # upper bounds on the diameter 2 R of each collection: the median and the largest
        "collection/interval 2 {d_mid} {d_max}",
        "collection/type 1 *",
        "",
    ],
    ids=["interval", "type", "default"],
)
def test_multi_finds_the_contacts_of_bin(packing, collections: str) -> None:
    """Forces and contact count of `neighbor 0.3 multi` equal those of `neighbor 0.3 bin`.

    Kicked polydisperse packing (radii about 0.65 to 1.35, several contacts per particle): the
    contact counts agree exactly and the forces to 1e-12 of the largest force (only the order
    of the sums may differ).
    """
    pack = packing(300, seed=4)
    diameters = 2.0 * pack.radius
    # interval bounds a little above the diameters they must hold (LAMMPS compares 2 R <= bound)
    d_mid = float(np.median(diameters))
    d_max = float(diameters.max()) * (1.0 + 1e-6)
    modify = collections.format(d_mid=repr(d_mid), d_max=repr(d_max))

    f_bin, n_bin = forces_and_contacts(pack.datafile, "neighbor 0.3 bin")
    multi = "neighbor 0.3 multi" + (f"\nneigh_modify {modify}" if modify else "")
    f_multi, n_multi = forces_and_contacts(pack.datafile, multi)

    assert n_bin > 2.0 * pack.n    # a jammed packing: several contacts per particle
    assert n_multi == n_bin
    scale = np.abs(f_bin).max()
    assert scale > 0.0
    np.testing.assert_allclose(f_multi, f_bin, rtol=0.0, atol=1e-12 * scale)
