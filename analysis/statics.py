"""Static properties of a relaxed packing: contacts, overlaps and the low-frequency modulus.

Units: R = 1 (mean radius), E* = 1; energies in E* R^3, volumes in R^3, moduli in E*.

Contacts
    Two particles a, b touch when r < R_a + R_b; the dimensionless overlap is
    eps = (R_a + R_b - r) / R_c with R_c = R_a R_b / (R_a + R_b). The contact number
    Z = 2 M / N counts M contacts among N particles. Rattlers, particles with fewer than 4
    contacts, carry no load; removing them can strip others below 4, so removal is repeated
    until no rattler is left, and Z without rattlers = 2 M' / N' over the rest.

Modulus from a uniaxial stretch
    A volume-preserving stretch with extension ratio 1 + delta along one axis (1/sqrt(1+delta)
    along the others) stores, to lowest order in delta, dU = (3/2) G delta^2 V, so

        G = 2 dU / (3 delta^2 V).

    dU(delta) = U(delta) - U(0) is fitted with a delta^2 (+ b delta^3) over the stretch
    increments before the first plastic event; a rearrangement shows up as dU growing slower
    than delta^2 or dropping.

Modulus from simple shear
    G = d sigma_xy / d gamma, the slope of the quasi-static stress-strain curve at small gamma.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import freud
import numpy as np

from analysis.errors import TooFewPointsError, require_finite
from analysis.geometry import freud_box, minimum_image

#: Fewest contacts of a load-bearing particle in 3D (frictionless spheres: d + 1 = 4).
MIN_CONTACTS = 4
#: Relative change of dU/delta^2 from its small-delta value that counts as a plastic event:
#: a contact that opens or closes within the steps bends the energy either way, while a smooth
#: response changes by well under 1% over 3 x 1e-6 (bench/modulus_protocols.out).
PLASTIC_TOLERANCE = 0.1


# --------------------------------------------------------------------------------------------
# Contacts
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ContactStats:
    """Contact numbers of one packing.

    Attributes
    ----------
    Z : float
        2 M / N over all particles.
    Z_no_rattlers : float
        2 M' / N' after recursive rattler removal (NaN if every particle is a rattler).
    n_rattlers : int
        Particles removed as rattlers.
    n_particles : int
        N.
    n_contacts : int
        M (distinct pairs).
    """

    Z: float
    Z_no_rattlers: float
    n_rattlers: int
    n_particles: int
    n_contacts: int


def _unique_pairs(pairs: np.ndarray) -> np.ndarray:
    pairs = np.asarray(pairs)
    if pairs.size == 0:
        return np.empty((0, 2), dtype=np.int64)
    if pairs.ndim != 2 or pairs.shape[1] != 2:
        shapes = {"pairs": pairs.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: pairs of shape (M, 2)")
    pairs = pairs.astype(np.int64)
    self_pairs = pairs[:, 0] == pairs[:, 1]
    if np.any(self_pairs):
        raise ValueError(f"pairs={pairs[self_pairs][:5].tolist()!r}: a particle cannot touch "
                         "itself")
    ordered = np.sort(pairs, axis=1)
    return np.unique(ordered, axis=0)


def contact_numbers(
    pairs: np.ndarray, ids: np.ndarray, min_contacts: int = MIN_CONTACTS
) -> ContactStats:
    """Contact number with and without rattlers.

    Parameters
    ----------
    pairs
        Shape (M, 2), int: particle ids of each contact. (i, j) and (j, i) count once.
    ids
        Shape (N,), int: ids of all particles (particles without contacts included).
    min_contacts
        Particles with fewer contacts are rattlers (removed recursively).

    Returns
    -------
    ContactStats

    Raises
    ------
    ValueError
        A pair names an id not in ``ids``, a self-contact, or an empty ``ids``.
    """
    ids = np.unique(np.asarray(ids, dtype=np.int64))
    if ids.size == 0:
        raise ValueError(f"ids={ids.tolist()!r}: at least one particle")
    unique = _unique_pairs(pairs)
    index = np.searchsorted(ids, unique)
    clipped = np.clip(index, 0, ids.size - 1)
    unknown = ids[clipped] != unique
    if np.any(unknown):
        unknown_ids = np.unique(unique[unknown])[:10].tolist()
        raise ValueError(f"contacts reference unknown particle ids {unknown_ids}")
    n = ids.size
    m = unique.shape[0]
    alive = np.ones(n, dtype=bool)
    edges = clipped
    while True:
        live_edges = edges[alive[edges[:, 0]] & alive[edges[:, 1]]]
        degree = np.bincount(live_edges.ravel(), minlength=n)
        rattlers = alive & (degree < min_contacts)
        if not np.any(rattlers):
            break
        alive &= ~rattlers
        edges = live_edges
    n_alive = int(alive.sum())
    m_alive = live_edges.shape[0]
    return ContactStats(
        Z=2.0 * m / n,
        Z_no_rattlers=2.0 * m_alive / n_alive if n_alive else float("nan"),
        n_rattlers=n - n_alive,
        n_particles=n,
        n_contacts=m,
    )


def find_contacts(
    positions: np.ndarray, radii: np.ndarray, box: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """All overlapping pairs of a periodic packing and their dimensionless overlaps.

    Parameters
    ----------
    positions
        Shape (N, 3), in R.
    radii
        Shape (N,), in R.
    box
        ``(Lx, Ly, Lz, xy, xz, yz)`` (LAMMPS tilt lengths).

    Returns
    -------
    pairs : numpy.ndarray
        Shape (M, 2), int64: 0-based indices i < j of touching particles (r < R_i + R_j).
    eps : numpy.ndarray
        Shape (M,): (R_i + R_j - r) / R_c, R_c = R_i R_j / (R_i + R_j).
    """
    positions = np.asarray(positions, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 3 or radii.shape != (positions.shape[0],):
        shapes = {"positions": positions.shape, "radii": radii.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: positions (N, 3) and radii (N,)")
    require_finite(positions, "positions")
    require_finite(radii, "radii")
    fbox = freud_box(box)
    wrapped = fbox.wrap(positions.astype(np.float32))
    query = freud.locality.AABBQuery(fbox, wrapped)
    nlist = query.query(
        wrapped, {"r_max": float(2.0 * radii.max()), "exclude_ii": True}
    ).toNeighborList()
    i = nlist.query_point_indices.astype(np.int64)
    j = nlist.point_indices.astype(np.int64)
    keep = i < j
    i, j = i[keep], j[keep]
    # distances in double precision from the minimum image of the unwrapped positions
    delta = positions[j] - positions[i]
    delta = minimum_image(delta, box)
    r = np.linalg.norm(delta, axis=1)
    touching = r < radii[i] + radii[j]
    i, j, r = i[touching], j[touching], r[touching]
    rc = radii[i] * radii[j] / (radii[i] + radii[j])
    eps = (radii[i] + radii[j] - r) / rc
    order = np.lexsort((j, i))
    return np.column_stack((i, j))[order], eps[order]


def mean_overlap(eps: np.ndarray) -> float:
    """Mean dimensionless overlap over contacts (NaN without contacts)."""
    eps = np.asarray(eps, dtype=float)
    return float(eps.mean()) if eps.size else float("nan")


# --------------------------------------------------------------------------------------------
# Modulus from a volume-preserving uniaxial stretch
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StretchModulus:
    """Shear modulus from a volume-preserving uniaxial stretch along one axis.

    Attributes
    ----------
    G : float
        2 a / (3 V), a the delta^2 coefficient of dU (E*).
    G_stderr : float
        Standard error of G from the fit (NaN when the fit has no residual degrees of freedom).
    a : float
        Coefficient of delta^2 in dU (E* R^3).
    b : float
        Coefficient of delta^3 (0 when not fitted).
    n_points : int
        Non-zero stretches used in the fit.
    delta_max : float
        Largest |delta| used.
    plastic : bool
        True when a plastic event was detected: dU dropped, or dU/delta^2 moved more than
        :data:`PLASTIC_TOLERANCE` away from its small-delta value. Only the stretches before the
        event are fitted.
    """

    G: float
    G_stderr: float
    a: float
    b: float
    n_points: int
    delta_max: float
    plastic: bool


def modulus_from_stretch(
    delta: np.ndarray,
    energy: np.ndarray,
    volume: float,
    delta_max: float | None = None,
    cubic: bool = True,
    tolerance: float = PLASTIC_TOLERANCE,
) -> StretchModulus:
    """Shear modulus from the elastic energy of a quasi-static volume-preserving stretch.

    Fits dU(delta) = U(delta) - U(0) = a delta^2 (+ b delta^3 when ``cubic`` and at least three
    usable stretches) by linear least squares, and returns G = 2 a / (3 V).

    Plastic events: the stretches are walked in order of increasing |delta| (separately for
    delta > 0 and delta < 0); the walk stops at the first one where dU decreases, is not
    positive, or where dU/delta^2 differs by more than ``tolerance`` (relative, either way) from
    its value at the smallest |delta|.
    Stretches from there on are excluded and ``plastic`` is set.

    Parameters
    ----------
    delta
        Shape (k,): extension ratios minus one; must include 0.
    energy
        Shape (k,): elastic energy U after relaxation at each delta (E* R^3).
    volume
        Box volume V (R^3, unchanged by the stretch).
    delta_max
        Only stretches with |delta| <= delta_max are considered (default: all).
    cubic
        Whether to fit the delta^3 term.
    tolerance
        Allowed relative change of dU/delta^2.

    Returns
    -------
    StretchModulus

    Raises
    ------
    ValueError
        No delta = 0 reference, a non-positive volume, or bad arrays (shapes, NaN or inf).
    TooFewPointsError
        No usable non-zero stretch.
    """
    delta = np.asarray(delta, dtype=float)
    energy = np.asarray(energy, dtype=float)
    if delta.ndim != 1 or delta.shape != energy.shape:
        shapes = {"delta": delta.shape, "energy": energy.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: delta and energy of shape (k,)")
    require_finite(delta, "delta")
    require_finite(energy, "energy")
    if not volume > 0:
        raise ValueError(f"volume={volume!r}: must be positive")
    zero = delta == 0.0
    if not np.any(zero):
        raise ValueError(f"delta={delta.tolist()!r}: must include the reference delta = 0")
    u0 = float(energy[zero].mean())
    limit = np.inf if delta_max is None else float(delta_max)
    usable: list[int] = []
    plastic = False
    for sign in (1.0, -1.0):
        side = np.flatnonzero((np.sign(delta) == sign) & (np.abs(delta) <= limit))
        side = side[np.argsort(np.abs(delta[side]))]
        previous = 0.0
        reference = None
        for index in side:
            du = energy[index] - u0
            ratio = du / delta[index] ** 2
            if reference is None:
                reference = ratio
            if du <= 0.0 or du < previous or abs(ratio - reference) > tolerance * reference:
                plastic = True
                break
            usable.append(int(index))
            previous = du
    if not usable:
        raise TooFewPointsError(0, 1, "modulus_from_stretch")
    d = delta[usable]
    du = energy[usable] - u0
    use_cubic = cubic and len(usable) >= 3
    design = np.column_stack((d**2, d**3)) if use_cubic else (d**2)[:, None]
    coef, _, _, _ = np.linalg.lstsq(design, du, rcond=None)
    p = design.shape[1]
    dof = len(usable) - p
    if dof > 0:
        residual = du - design @ coef
        s2 = float(residual @ residual) / dof
        cov = s2 * np.linalg.pinv(design.T @ design)
        a_stderr = float(np.sqrt(max(cov[0, 0], 0.0)))
    else:
        a_stderr = float("nan")
    a = float(coef[0])
    factor = 2.0 / (3.0 * volume)
    return StretchModulus(
        G=factor * a,
        G_stderr=factor * a_stderr,
        a=a,
        b=float(coef[1]) if use_cubic else 0.0,
        n_points=len(usable),
        delta_max=float(np.abs(d).max()),
        plastic=plastic,
    )


@dataclass(frozen=True)
class CombinedModulus:
    """Robust combination of the stretch moduli along the three axes.

    Attributes
    ----------
    G : float
        Median of G over the non-plastic axes (over all axes if every one was plastic).
    spread : float
        max - min of G over the axes entering the median (0 for a single axis).
    n_axes : int
        Axes given.
    n_plastic : int
        Axes with a plastic event.
    """

    G: float
    spread: float
    n_axes: int
    n_plastic: int


def combine_axes(moduli: Sequence[StretchModulus]) -> CombinedModulus:
    """Combine the moduli from stretches along x, y and z.

    The median of the axes without plastic events is robust to one outlier; when every axis
    rearranged, the median of all (each fitted before its event) is returned and
    ``n_plastic == n_axes`` tells the caller. Axes with a non-finite G (no elastic point at
    all) are ignored; if none is left, G and spread are NaN.

    Raises
    ------
    ValueError
        An empty sequence.
    """
    if len(moduli) == 0:
        raise ValueError("moduli=[]: at least one axis")
    clean = [m.G for m in moduli if not m.plastic and np.isfinite(m.G)]
    values = np.asarray(clean if clean else [m.G for m in moduli], dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return CombinedModulus(G=float("nan"), spread=float("nan"), n_axes=len(moduli),
                               n_plastic=sum(1 for m in moduli if m.plastic))
    return CombinedModulus(
        G=float(np.median(values)),
        spread=float(values.max() - values.min()),
        n_axes=len(moduli),
        n_plastic=sum(1 for m in moduli if m.plastic),
    )


# --------------------------------------------------------------------------------------------
# Modulus from simple shear
# --------------------------------------------------------------------------------------------


class ShearModulus(NamedTuple):
    """Shear modulus from quasi-static simple shear: unpacks as ``(G, stderr)`` (E*)."""

    G: float
    stderr: float


def modulus_from_shear(
    gamma: np.ndarray, sigma_xy: np.ndarray, gamma_max: float | None = None
) -> ShearModulus:
    """Shear modulus G = d sigma_xy / d gamma from a small quasi-static simple shear.

    Straight-line least squares sigma_xy = sigma_0 + G gamma over |gamma| <= gamma_max (a
    residual stress sigma_0 is allowed); the standard error is the usual one of the slope.

    Parameters
    ----------
    gamma
        Shape (k,): shear strains (dimensionless), including 0 if measured.
    sigma_xy
        Shape (k,): shear stress after relaxation at each strain (E*).
    gamma_max
        Largest |gamma| used (default: all).

    Returns
    -------
    ShearModulus
        ``(G, stderr)``; stderr is NaN with exactly two points.

    Raises
    ------
    TooFewPointsError
        Fewer than two distinct strains.
    ValueError
        Bad arrays (shapes, NaN or inf).
    """
    gamma = np.asarray(gamma, dtype=float)
    sigma_xy = np.asarray(sigma_xy, dtype=float)
    if gamma.ndim != 1 or gamma.shape != sigma_xy.shape:
        shapes = {"gamma": gamma.shape, "sigma_xy": sigma_xy.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: gamma and sigma_xy of shape (k,)")
    require_finite(gamma, "gamma")
    require_finite(sigma_xy, "sigma_xy")
    keep = np.abs(gamma) <= (np.inf if gamma_max is None else gamma_max)
    g, s = gamma[keep], sigma_xy[keep]
    if np.unique(g).size < 2:
        raise TooFewPointsError(int(np.unique(g).size), 2, "modulus_from_shear")
    design = np.column_stack((np.ones_like(g), g))
    coef, _, _, _ = np.linalg.lstsq(design, s, rcond=None)
    dof = g.size - 2
    if dof > 0:
        residual = s - design @ coef
        s2 = float(residual @ residual) / dof
        stderr = float(np.sqrt(s2 / np.sum((g - g.mean()) ** 2)))
    else:
        stderr = float("nan")
    return ShearModulus(G=float(coef[1]), stderr=stderr)
