"""Independent numpy reference of the SPG model and packing builders for the plugin tests.

Every formula here is re-derived from ``docs/model.md`` (the physics of the project); nothing is
imported from, or transcribed out of, the C++ plugin, so that a test comparing the two compares
two independent implementations.

Units: mean radius R = 1, contact modulus E* = 1, solvent viscosity eta_s = 1 unless given.

Conventions
-----------
For a pair (a, b): ``d = x_a - x_b`` (minimum image), ``r = |d|``, ``n = d / r``,
``Rc = Ra Rb / (Ra + Rb)``, ``eps = (Ra + Rb - r) / Rc``. Pair force vectors are the forces on
``a`` from ``b``; ``b`` feels the opposite force.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Joints of the piecewise ("generalized Hertz") law.
EPS1 = 0.1
EPS2 = 0.2
#: Piecewise prefactors: the values that make the force C eps^n continuous at both joints,
#: C2 EPS1^3 = EPS1^1.5 and C3 EPS2^5 = C2 EPS2^3, published rounded as 31.62 and 790.6
#: (docs/model.md#elastic-forces).
C2 = EPS1**1.5 / EPS1**3
C3 = C2 * EPS2**3 / EPS2**5
#: Hindered-settling factor of the far-field drag.
F_PHI = 0.01


@dataclass(frozen=True)
class Law:
    """An elastic force law of docs/model.md#elastic-forces.

    Parameters
    ----------
    kind
        ``"power"`` (C = 1, fixed exponent) or ``"piecewise"`` (generalized Hertz).
    n
        Exponent of the power law (ignored by the piecewise law).
    """

    kind: str
    n: float = 1.5

    @property
    def pair_style(self) -> str:
        """The law as `pair_style spg` arguments, e.g. ``"power 2.5"``."""
        return f"power {self.n!r}" if self.kind == "power" else "piecewise"

    def coefficients(self, eps: ArrayLike) -> tuple[NDArray, NDArray]:
        """Prefactor C and exponent n of the law at overlaps ``eps`` (same shape)."""
        eps = np.asarray(eps, dtype=float)
        if self.kind == "power":
            return np.ones_like(eps), np.full_like(eps, self.n)
        c = np.where(eps <= EPS1, 1.0, np.where(eps <= EPS2, C2, C3))
        n = np.where(eps <= EPS1, 1.5, np.where(eps <= EPS2, 3.0, 5.0))
        return c, n

    def force(self, eps: ArrayLike, rc: ArrayLike, estar: float = 1.0) -> NDArray:
        """Elastic repulsion f = (4/3) C E* eps^n Rc^2 (force units)."""
        c, n = self.coefficients(eps)
        return 4.0 / 3.0 * c * estar * np.asarray(eps) ** n * np.asarray(rc) ** 2

    def energy(self, eps: ArrayLike, rc: ArrayLike, estar: float = 1.0) -> NDArray:
        """Pair energy U = int_0^h f dh' with h = eps Rc, integrated piece by piece.

        Power law: U = (4/3) E* Rc^3 eps^(n+1) / (n+1). Piecewise: the three pieces are
        integrated over the clipped ranges [0, min(eps, EPS1)], [EPS1, clip(eps, EPS1, EPS2)]
        and [EPS2, max(eps, EPS2)], so that U is continuous by construction.
        """
        eps = np.asarray(eps, dtype=float)
        rc = np.asarray(rc, dtype=float)
        if self.kind == "power":
            psi = eps ** (self.n + 1.0) / (self.n + 1.0)
        else:
            e1 = np.minimum(eps, EPS1)
            e2 = np.clip(eps, EPS1, EPS2)
            e3 = np.maximum(eps, EPS2)
            psi = e1**2.5 / 2.5 + C2 * (e2**4 - EPS1**4) / 4.0 + C3 * (e3**6 - EPS2**6) / 6.0
        return 4.0 / 3.0 * estar * rc**3 * psi

    def stiffness(self, eps: ArrayLike, rc: ArrayLike, estar: float = 1.0) -> NDArray:
        """Normal contact stiffness df/dh = (4/3) E* C n eps^(n-1) Rc (force/length)."""
        c, n = self.coefficients(eps)
        return 4.0 / 3.0 * estar * c * n * np.asarray(eps) ** (n - 1.0) * np.asarray(rc)


HERTZ = Law("power", 1.5)
#: The laws of the acceptance list: the study's power laws, a generic exponent, piecewise.
ALL_LAWS = (Law("power", 1.5), Law("power", 3.0), Law("power", 5.0), Law("power", 2.5),
            Law("piecewise"))


def mobility(mean_radius: float = 1.0, eta: float = 1.0, fphi: float = F_PHI) -> float:
    """Far-field mobility M = f_phi / (6 pi R eta_s) (length / (force time))."""
    return fphi / (6.0 * np.pi * mean_radius * eta)


@dataclass(frozen=True)
class Box:
    """A periodic (possibly triclinic) LAMMPS box.

    Parameters
    ----------
    lo
        Lower corner (xlo, ylo, zlo), shape (3,).
    lengths
        Edge lengths (lx, ly, lz), shape (3,).
    tilts
        Tilt factors (xy, xz, yz).
    """

    lo: NDArray
    lengths: NDArray
    tilts: tuple[float, float, float] = (0.0, 0.0, 0.0)
    h: NDArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lx, ly, lz = self.lengths
        xy, xz, yz = self.tilts
        # columns: the edge vectors a, b, c
        object.__setattr__(self, "h", np.array([[lx, xy, xz], [0.0, ly, yz], [0.0, 0.0, lz]]))

    @property
    def volume(self) -> float:
        """Box volume lx ly lz."""
        return float(np.prod(self.lengths))

    @property
    def triclinic(self) -> bool:
        """True if any tilt factor is non-zero."""
        return any(t != 0.0 for t in self.tilts)

    @classmethod
    def from_lammps(cls, lmp) -> Box:
        """The current box of a LAMMPS instance."""
        lo, hi, xy, yz, xz, _, _ = lmp.extract_box()
        return cls(np.array(lo), np.array(hi) - np.array(lo), (xy, xz, yz))


def minimum_image(d: NDArray, box: Box) -> NDArray:
    """Separation vectors (..., 3) wrapped to the nearest image (fractional coordinates)."""
    s = d @ np.linalg.inv(box.h).T
    return (s - np.rint(s)) @ box.h.T


@dataclass(frozen=True)
class Contacts:
    """All overlapping pairs of a configuration, each periodic image counted.

    Attributes
    ----------
    i, j
        Atom indices (0-based) of a and b, shape (P,).
    image
        Integer lattice vector m of the image of b: d = x_a - (x_b + H m), shape (P, 3).
    d
        Separation vectors x_a - x_b(image), shape (P, 3).
    r, rc, eps
        Distance, contact radius, dimensionless overlap, shape (P,).
    """

    i: NDArray
    j: NDArray
    image: NDArray
    d: NDArray
    r: NDArray
    rc: NDArray
    eps: NDArray

    @property
    def normal(self) -> NDArray:
        """Unit vectors n_perp = d / r, shape (P, 3)."""
        return self.d / self.r[:, None]


def find_contacts(x: NDArray, radii: NDArray, box: Box) -> Contacts:
    """Every overlapping pair (r < Ra + Rb) over all periodic images, each pair once.

    Brute force: for each a, the separations to all b > a in fractional coordinates are wrapped
    to [-1/2, 1/2) and the 27 neighbouring images are tested, so boxes smaller than twice the
    interaction range are handled as LAMMPS handles them (several images may touch).

    Parameters
    ----------
    x
        Positions, shape (N, 3).
    radii
        Radii, shape (N,).
    box
        The periodic box.
    """
    hinv = np.linalg.inv(box.h)
    shifts = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    out: dict[str, list] = {k: [] for k in ("i", "j", "image")}
    for a in range(len(x) - 1):
        b = np.arange(a + 1, len(x))
        s = (x[a] - x[b]) @ hinv.T
        m0 = np.rint(s)
        m = m0[:, None, :] + shifts[None, :, :]  # (nb, 27, 3)
        d = (s[:, None, :] - m) @ box.h.T
        r2 = np.einsum("bsk,bsk->bs", d, d)
        radsum = radii[a] + radii[b]
        bb, ss = np.nonzero(r2 < radsum[:, None] ** 2)
        out["i"].append(np.full(len(bb), a))
        out["j"].append(b[bb])
        out["image"].append(m[bb, ss])
    i = np.concatenate(out["i"]).astype(int)
    j = np.concatenate(out["j"]).astype(int)
    image = np.concatenate(out["image"]).reshape(-1, 3)
    d = x[i] - x[j] - image @ box.h.T
    r = np.linalg.norm(d, axis=1)
    rc = radii[i] * radii[j] / (radii[i] + radii[j])
    eps = (radii[i] + radii[j] - r) / rc
    return Contacts(i, j, image, d, r, rc, eps)


def pair_forces(
    c: Contacts,
    law: Law,
    u: NDArray | None = None,
    *,
    ehd: bool = False,
    mu: float = 0.0,
    eta: float = 1.0,
    estar: float = 1.0,
    edge_rates: NDArray | None = None,
) -> NDArray:
    """Force on a from b for every contact: elastic repulsion plus near-field drag.

    f = f_elas n - (|f_EHD| + mu f_elas) t with t = u_par / |u_par|,
    |f_EHD| = (eta_s C |u_par| E* Rc^3)^(1/2) eps^((2n+1)/4) and
    u_par = u_ab - (u_ab . n) n; no near-field force where u_par = 0.

    Parameters
    ----------
    c
        The contacts.
    law
        The elastic law (C, n of the drag are those of the law at each overlap).
    u
        Velocities, shape (N, 3); required for near-field drag.
    ehd, mu, eta, estar
        Near-field switches and material constants, as in `pair_style spg`.
    edge_rates
        Time derivative of the box matrix H (3, 3) under Lees-Edwards shear: the image
        x_b + H m of b moves with u_b + (dH/dt) m.

    Returns
    -------
    numpy.ndarray
        Shape (P, 3).
    """
    felas = law.force(c.eps, c.rc, estar)
    f = felas[:, None] * c.normal
    if not ehd and mu == 0.0:
        return f
    uab = u[c.i] - u[c.j]
    if edge_rates is not None:
        uab = uab - c.image @ np.asarray(edge_rates).T
    n = c.normal
    upar = uab - np.einsum("pk,pk->p", uab, n)[:, None] * n
    speed = np.linalg.norm(upar, axis=1)
    cc, nn = law.coefficients(c.eps)
    mag = mu * felas
    if ehd:
        mag = mag + np.sqrt(eta * cc * speed * estar * c.rc**3) * c.eps ** ((2 * nn + 1) / 4)
    moving = speed > 0.0
    t = np.zeros_like(upar)
    t[moving] = upar[moving] / speed[moving, None]
    return f - mag[:, None] * t


def atom_forces(c: Contacts, fpair: NDArray, n_atoms: int) -> NDArray:
    """Net pair force on each atom, shape (N, 3)."""
    out = np.zeros((n_atoms, 3))
    np.add.at(out, c.i, fpair)
    np.add.at(out, c.j, -fpair)
    return out


def virial_pressure(c: Contacts, fpair: NDArray, volume: float) -> NDArray:
    """Virial part of the pressure tensor, P = -sigma = (1/V) sum_pairs f_ab (x_a - x_b).

    Component P[k, l] = (1/V) sum f_k d_l: the first index is that of the force, the second
    that of the separation, as in sigma = -(1/V) sum f_ab (x_a - x_b) of
    docs/model.md#stress-and-normal-stress-differences. Shape (3, 3).
    """
    return np.einsum("pk,pl->kl", fpair, c.d) / volume


def lammps_order(p: NDArray) -> NDArray:
    """A 3x3 tensor as LAMMPS's six components (xx, yy, zz, xy, xz, yz)."""
    return np.array([p[0, 0], p[1, 1], p[2, 2], p[0, 1], p[0, 2], p[1, 2]])


def polydisperse_radii(n: int, rng: np.random.Generator, cv: float = 0.2) -> NDArray:
    """Radii uniform on mean (1 +- sqrt(3) cv), rescaled to sample mean exactly 1."""
    half = np.sqrt(3.0) * cv
    radii = rng.uniform(1.0 - half, 1.0 + half, n)
    return radii / radii.mean()


def random_configuration(
    n: int, phi: float, seed: int, tilts: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> tuple[Box, NDArray, NDArray]:
    """Uniformly random positions of polydisperse spheres at volume fraction ``phi``.

    The box is cubic in its edge lengths with volume sum(4/3 pi R^3) / phi; ``tilts`` are the
    tilt factors as fractions of the edge length.

    Returns
    -------
    tuple
        (box, positions (N, 3), radii (N,)).
    """
    rng = np.random.default_rng(seed)
    radii = polydisperse_radii(n, rng)
    side = (np.sum(4.0 / 3.0 * np.pi * radii**3) / phi) ** (1.0 / 3.0)
    box = Box(np.zeros(3), np.full(3, side), tuple(t * side for t in tilts))
    x = rng.uniform(0.0, 1.0, (n, 3)) @ box.h.T
    return box, x, radii


def write_data(
    path: Path, box: Box, x: NDArray, radii: NDArray, v: NDArray | None = None
) -> Path:
    """Write a LAMMPS data file for ``atom_style sphere`` (density 1, one type, ids 1..N)."""
    def num(value: float) -> str:
        return repr(float(value))  # shortest text that reads back to the same double

    lines = ["SPG plugin test configuration", "", f"{len(x)} atoms", "1 atom types", ""]
    for k, name in enumerate("xyz"):
        lo, hi = box.lo[k], box.lo[k] + box.lengths[k]
        lines.append(f"{num(lo)} {num(hi)} {name}lo {name}hi")
    if box.triclinic:
        lines.append(" ".join(num(t) for t in box.tilts) + " xy xz yz")
    lines += ["", "Atoms # sphere", ""]
    lines += [
        f"{k + 1} 1 {num(2.0 * radii[k])} 1.0 " + " ".join(num(c) for c in x[k])
        for k in range(len(x))
    ]
    if v is not None:
        lines += ["", "Velocities", ""]
        lines += [f"{k + 1} " + " ".join(num(c) for c in v[k]) + " 0 0 0" for k in range(len(x))]
    path.write_text("\n".join(lines) + "\n")
    return path
