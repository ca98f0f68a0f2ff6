"""The affine neighbor-list rebuild check of fix spg/overdamped (`neigh affine`, the default).

Under shear the fix replaces LAMMPS's distance check, which counts the affine displacement of
every atom (up to the strain per step times Ly) and the motion of the box corners, by one on
the non-affine displacement and the affine change of the separations of neighbours. It must
rebuild rarely and still find every contact: the trajectory must be that of a run that
rebuilds on every step.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from spg_lammps import State, start, state
from spg_reference import minimum_image

from analysis.lammps_plugin import open_lammps


def sheared(datafile: Path, log: Path, neigh: str, check: str, steps: int) -> tuple[State, int]:
    """Shear a packing (EHD and friction) at 2e-3 strain per step; final state and builds."""
    lmp = open_lammps(["-screen", "none", "-log", str(log)])
    try:
        start(lmp, datafile, "power 1.5 ehd yes mu 0.1")
        lmp.commands_string(f"""
            neigh_modify delay 0 every 1 check {check}
            change_box all triclinic
            timestep 10.0
            fix shear all deform 1 xy erate 2e-4 remap v
            fix flow all spg/overdamped shear yes neigh {neigh}
            thermo {steps}
            run {steps}
            """)
        s = state(lmp)
    finally:
        lmp.close()
    builds = int(re.findall(r"Neighbor list builds = (\d+)", log.read_text())[-1])
    return s, builds


def test_affine_check_rebuilds_rarely_and_keeps_the_trajectory(packing, tmp_path: Path) -> None:
    """Strain 1.2 at 2e-3 per step (two box flips): same trajectory as rebuilding every step.

    Positions agree to 1e-9 and forces to 1e-8 of their scale with the run that rebuilds on
    every step (check no); LAMMPS's own check rebuilds several times more often.
    """
    pack = packing(500, seed=3)
    steps = 600
    ref, builds_ref = sheared(pack.datafile, tmp_path / "every.log", "affine", "no", steps)
    aff, builds_aff = sheared(pack.datafile, tmp_path / "affine.log", "affine", "yes", steps)
    lam, builds_lam = sheared(pack.datafile, tmp_path / "lammps.log", "lammps", "yes", steps)
    assert builds_ref >= steps
    assert builds_aff < builds_lam / 3
    for s in (aff, lam):
        np.testing.assert_allclose(s.box.tilts, ref.box.tilts, rtol=0.0, atol=1e-12)
        d = minimum_image(s.x - ref.x, ref.box)
        assert np.abs(d).max() < 1e-9
        scale = np.abs(ref.f).max()
        np.testing.assert_allclose(s.f, ref.f, rtol=0.0, atol=1e-8 * scale)
    assert abs(ref.box.tilts[0]) < 0.5 * ref.box.lengths[0]


def test_lammps_check_is_back_after_a_sheared_run(packing, tmp_path: Path) -> None:
    """After a run with the affine check, a run without shear rebuilds with LAMMPS's check.

    The fix switches LAMMPS's own check off only for the runs it drives; a relaxation of a
    kicked packing with a small skin afterwards must rebuild.
    """
    pack = packing(250, seed=2)
    log = tmp_path / "log.lammps"
    lmp = open_lammps(["-screen", "none", "-log", str(log)])
    try:
        start(lmp, pack.datafile)
        lmp.commands_string("""
            change_box all triclinic
            timestep 10.0
            fix shear all deform 1 xy erate 1e-4 remap v
            fix flow all spg/overdamped shear yes
            run 20
            unfix flow
            unfix shear
            displace_atoms all random 0.05 0.05 0.05 4711 units box
            neighbor 0.01 bin
            fix relax all spg/overdamped
            run 50
            """)
    finally:
        lmp.close()
    builds = [int(b) for b in re.findall(r"Neighbor list builds = (\d+)", log.read_text())]
    assert builds[-1] > 0
