"""Small drivers of LAMMPS instances for the plugin tests: set-up, state by atom id, energies."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from spg_reference import Box

#: Folder of the Python interpreter running the tests: its `lmp` and `mpirun` are the wheel's.
BIN = Path(sys.executable).parent


def start(
    lmp,
    datafile: Path,
    pair: str = "power 1.5",
    *,
    skin: float = 0.3,
    newton: bool = True,
) -> None:
    """Read a sphere data file into ``lmp`` and switch on `pair_style spg <pair>`.

    Ghost velocities are communicated (needed by the near-field drag), atoms are never
    re-sorted, and `c_epot` / `c_press` (virial pressure tensor) are defined and printed by
    thermo, so that they are evaluated on every step with thermo output.
    """
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        atom_modify map array sort 0 0.0
        boundary p p p
        newton {"on" if newton else "off"}
        comm_modify vel yes
        read_data {datafile}
        pair_style spg {pair}
        pair_coeff * *
        neighbor {skin} bin
        neigh_modify delay 0 every 1 check yes
        compute epot all pe
        compute press all pressure NULL virial
        thermo_style custom step c_epot c_press[*]
        thermo_modify norm no
        """)


@dataclass(frozen=True)
class State:
    """Per-atom arrays of a LAMMPS instance in atom-id order (copies).

    Attributes
    ----------
    x, v, f
        Positions, velocities, forces, shape (N, 3).
    radius
        Radii, shape (N,).
    image
        Image flags, shape (N, 3).
    box
        The box.
    """

    x: NDArray
    v: NDArray
    f: NDArray
    radius: NDArray
    image: NDArray
    box: Box

    @property
    def unwrapped(self) -> NDArray:
        """Unwrapped positions x + H image, shape (N, 3)."""
        return self.x + self.image @ self.box.h.T


def _order(lmp) -> NDArray:
    n = lmp.extract_global("nlocal")
    return np.argsort(lmp.numpy.extract_atom("id")[:n])


def state(lmp) -> State:
    """The current per-atom state, sorted by atom id (serial runs)."""
    n = lmp.extract_global("nlocal")
    order = _order(lmp)
    raw = lmp.numpy.extract_atom("image")[:n]
    image = np.stack([(raw & 1023) - 512, ((raw >> 10) & 1023) - 512, (raw >> 20) - 512], axis=1)

    def get(name: str) -> NDArray:
        return np.array(lmp.numpy.extract_atom(name)[:n][order])

    return State(get("x"), get("v"), get("f"), get("radius"), image[order], Box.from_lammps(lmp))


def set_positions(lmp, x: NDArray) -> None:
    """Overwrite the positions of all atoms (given in atom-id order)."""
    n = lmp.extract_global("nlocal")
    lmp.numpy.extract_atom("x")[:n][_order(lmp)] = x


def set_velocities(lmp, v: NDArray) -> None:
    """Overwrite the velocities of all atoms (given in atom-id order)."""
    n = lmp.extract_global("nlocal")
    lmp.numpy.extract_atom("v")[:n][_order(lmp)] = v


def evaluate(lmp) -> None:
    """Recompute forces, energy and virial of the present configuration (`run 0`)."""
    lmp.command("run 0 post no")


def energy(lmp) -> float:
    """Total pair energy of the last evaluation (not normalised)."""
    return float(lmp.extract_compute("epot", 0, 0))


def virial(lmp) -> NDArray:
    """Virial pressure tensor (xx, yy, zz, xy, xz, yz) of the last evaluation."""
    return np.array(lmp.numpy.extract_compute("press", 0, 1), dtype=float)


def run_lmp(script: Path, ranks: int = 1, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run the wheel's `lmp` on an input file (through `mpirun -np ranks` if ranks > 1).

    The plugin is found through the `lammps.plugins` entry point. Raises
    :class:`subprocess.CalledProcessError` with LAMMPS's output on failure.
    """
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    cmd = [str(BIN / "lmp"), "-in", script.name, "-log", "log.lammps", "-screen", "none"]
    if ranks > 1:
        cmd = [str(BIN / "mpirun"), "-np", str(ranks), *cmd]
    return subprocess.run(
        cmd, cwd=script.parent, env=env, capture_output=True, text=True, check=True,
        timeout=timeout,
    )
