"""LAMMPS data files of sphere packings (``atom_style sphere``): write and read."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Configuration:
    """Particles in a periodic triclinic box.

    Attributes
    ----------
    ids : ndarray of int, shape (N,)
    positions : ndarray, shape (N, 3)
    radii : ndarray, shape (N,)
    box : tuple
        (Lx, Ly, Lz, xy, xz, yz), the LAMMPS box edges and tilts.
    lo : tuple
        (xlo, ylo, zlo).
    """

    ids: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    box: tuple[float, float, float, float, float, float]
    lo: tuple[float, float, float]


def write_lammps_data(
    path: str | os.PathLike, positions: np.ndarray, radii: np.ndarray, box_length: float,
    comment: str = "SPG packing",
) -> None:
    """Write a cubic periodic packing as a triclinic (zero tilt) data file, atomically.

    The box is triclinic from the start so that the shear runs can tilt it.
    Densities are 1, so masses are 4/3 pi R^3 (inertia plays no role in the model).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(radii)
    lines = [
        f"# {comment}",
        "",
        f"{n} atoms",
        "1 atom types",
        "",
        f"0.0 {box_length:.17g} xlo xhi",
        f"0.0 {box_length:.17g} ylo yhi",
        f"0.0 {box_length:.17g} zlo zhi",
        "0.0 0.0 0.0 xy xz yz",
        "",
        "Atoms # sphere",
        "",
    ]
    lines += [
        f"{i + 1} 1 {2.0 * r:.17g} 1.0 {x:.17g} {y:.17g} {z:.17g}"
        for i, (r, (x, y, z)) in enumerate(zip(radii, positions, strict=True))
    ]
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


def read_lammps_data(path: str | os.PathLike) -> Configuration:
    """Read a data file of ``atom_style sphere`` written by LAMMPS or :func:`write_lammps_data`."""
    lo = [0.0, 0.0, 0.0]
    hi = [0.0, 0.0, 0.0]
    tilt = [0.0, 0.0, 0.0]
    rows: list[list[float]] = []
    section = None
    with open(path) as handle:
        for raw in handle:
            line = raw.split("#")[0].strip()
            if not line:
                continue
            words = line.split()
            if words[-2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
                k = "xyz".index(words[-1][0])
                lo[k], hi[k] = float(words[0]), float(words[1])
            elif words[-3:] == ["xy", "xz", "yz"]:
                tilt = [float(w) for w in words[:3]]
            elif words[0][0].isalpha():
                section = words[0]
            elif section == "Atoms":
                rows.append([float(w) for w in words[:7]])
    data = np.array(rows)
    order = np.argsort(data[:, 0])
    data = data[order]
    lengths = [hi[k] - lo[k] for k in range(3)]
    return Configuration(
        ids=data[:, 0].astype(int),
        positions=data[:, 4:7],
        radii=0.5 * data[:, 2],
        box=(lengths[0], lengths[1], lengths[2], tilt[0], tilt[1], tilt[2]),
        lo=(lo[0], lo[1], lo[2]),
    )


@dataclass(frozen=True)
class StaticsProtocol:
    """The quasi-static deformations of one packing, as printed by ``in.statics``.

    Attributes
    ----------
    energy0 : float
        Elastic energy of the relaxed reference (E* R^3).
    volume : float
        Box volume (R^3).
    n_particles : int
    n_contacts : float
        Contacts counted by pair spg.
    sum_eps : float
        Sum of the dimensionless overlaps of those contacts.
    sigma_xy0 : float
        Residual shear stress of the reference (E*).
    stretch : dict
        Axis ("x", "y", "z") -> (delta (k,), energy (k,)).
    shear : tuple
        (gamma (k,), sigma_xy (k,)).
    """

    energy0: float
    volume: float
    n_particles: int
    n_contacts: float
    sum_eps: float
    sigma_xy0: float
    stretch: dict[str, tuple[np.ndarray, np.ndarray]]
    shear: tuple[np.ndarray, np.ndarray]


def read_statics_protocol(path: str | os.PathLike) -> StaticsProtocol:
    """Read the table written by ``lammps_inputs/in.statics``."""
    reference = None
    stretch: dict[str, list[tuple[float, float]]] = {}
    shear: list[tuple[float, float]] = []
    with open(path) as handle:
        for raw in handle:
            words = raw.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0] == "reference":
                reference = [float(w) for w in words[2:8]]
            elif words[0].startswith("stretch_"):
                stretch.setdefault(words[0][-1], []).append((float(words[1]), float(words[2])))
            elif words[0] == "shear":
                shear.append((float(words[1]), float(words[2])))
    if reference is None:
        raise ValueError(f"{path}: no 'reference' line: the statics run did not finish")
    u0, volume, n, ncontact, sumeps, sxy0 = reference
    return StaticsProtocol(
        energy0=u0,
        volume=volume,
        n_particles=int(n),
        n_contacts=ncontact,
        sum_eps=sumeps,
        sigma_xy0=sxy0,
        stretch={k: tuple(np.array(v).T) for k, v in stretch.items()},
        shear=tuple(np.array(shear).T) if shear else (np.empty(0), np.empty(0)),
    )
