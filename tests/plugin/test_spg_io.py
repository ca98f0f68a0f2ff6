"""Restart files and data files keep the pair settings and reproduce the forces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from spg_lammps import energy, evaluate, set_velocities, start, state, virial

from analysis.lammps_plugin import open_lammps

#: Settings that differ from every default, so that a lost setting changes the forces.
SETTINGS = ["power 2.5 ehd yes mu 0.1 estar 2.0 eta 3.0", "piecewise mu 0.05 estar 0.5"]
OUTPUT = """
compute epot all pe
compute press all pressure NULL virial
thermo_style custom step c_epot c_press[*]
thermo_modify norm no
"""


def reference(pack, settings: str, rng, folder: Path) -> tuple[dict, Path, Path]:
    """Forces, energy, virial of a packing with random velocities; its restart and data files."""
    lmp = open_lammps()
    try:
        start(lmp, pack.datafile, settings)
        set_velocities(lmp, rng.normal(scale=1e-2, size=(pack.n, 3)))
        evaluate(lmp)
        s = state(lmp)
        out = {"f": s.f, "x": s.x, "v": s.v, "r": s.radius, "e": energy(lmp), "p": virial(lmp)}
        restart, data = folder / "state.restart", folder / "state.data"
        lmp.command(f"write_restart {restart}")
        lmp.command(f"write_data {data}")
    finally:
        lmp.close()
    return out, restart, data


def check_same(lmp, ref: dict) -> None:
    """``lmp`` (already set up) reproduces the reference state and its forces.

    Up to the last bits: the wrapping into the triclinic box at each set-up may change those of
    the positions, and write_data prints 16 significant digits, one short of a double.
    """
    lmp.commands_string(OUTPUT)
    evaluate(lmp)
    s = state(lmp)
    np.testing.assert_allclose(s.x, ref["x"], rtol=0.0, atol=1e-13)
    np.testing.assert_allclose(s.v, ref["v"], rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(s.radius, ref["r"], rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(s.f, ref["f"], rtol=1e-10, atol=1e-12 * np.abs(ref["f"]).max())
    assert energy(lmp) == pytest.approx(ref["e"], rel=1e-12)
    np.testing.assert_allclose(virial(lmp), ref["p"], rtol=1e-11, atol=1e-14)


@pytest.mark.parametrize("settings", SETTINGS)
def test_restart_round_trip(packing, rng, tmp_path: Path, settings: str) -> None:
    """read_restart restores law, exponent, near field and constants without a pair_style."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    ref, restart, _ = reference(pack, settings, rng, tmp_path)
    lmp = open_lammps()
    try:
        lmp.commands_string(f"read_restart {restart}\ncomm_modify vel yes")
        check_same(lmp, ref)
    finally:
        lmp.close()


@pytest.mark.parametrize("settings", SETTINGS)
def test_data_file_round_trip(packing, rng, tmp_path: Path, settings: str) -> None:
    """write_data keeps positions, velocities and radii; read_data accepts its Pair Coeffs."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    ref, _, data = reference(pack, settings, rng, tmp_path)
    assert "Pair Coeffs # spg" in data.read_text()
    lmp = open_lammps()
    try:
        lmp.commands_string(f"""
            units lj
            atom_style sphere
            atom_modify map array sort 0 0.0
            comm_modify vel yes
            pair_style spg {settings}
            read_data {data}
            """)
        check_same(lmp, ref)
    finally:
        lmp.close()


def test_restart_with_other_settings_differs(packing, rng, tmp_path: Path) -> None:
    """Control: the two settings give different forces, so the round trips test something."""
    pack = packing(250, tilts=(0.2, 0.1, -0.15), maxiter=60)
    first, _, _ = reference(pack, SETTINGS[0], np.random.default_rng(1), tmp_path)
    second, _, _ = reference(pack, SETTINGS[1], np.random.default_rng(1), tmp_path)
    default, _, _ = reference(pack, "power 1.5", np.random.default_rng(1), tmp_path)
    for other in (second, default):
        assert np.abs(first["f"] - other["f"]).max() > 1e-3 * np.abs(first["f"]).max()
