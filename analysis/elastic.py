"""Elastic constants and mechanical stability of a packing, from the plugin's compute spg/elastic.

Units: E* = 1 (moduli and stresses in E*), R = 1 (lengths), so stiffnesses (eigenvalues of the
Hessian) are in E* R.

Strain modes and Voigt order
    The six modes are the homogeneous deformations x -> (I + eps E_a) x at fixed fractional
    coordinates, E_a = e_i e_j^T with (i, j) = xx, yy, zz, yz, xz, xy (Voigt order 1 ... 6):
    three stretches of an axis and LAMMPS's three tilts, which are simple shears
    (``change_box all xy delta <eps ly> remap`` is the mode xy of an orthogonal box). Shear
    strains are engineering strains (gamma = 2 eps_ij).

Box constants (what the compute reports)
    C_ab = (1/V) d^2 U / d eps_a d eps_b, the energy's Hessian in these six modes, pre-stress
    included; affine (every atom moved with the box) or relaxed (linear response, the atoms
    at mechanical equilibrium at every strain). C_66 is d sigma_xy / d gamma of a simple shear
    xy, the slope that a quasi-static shear measures, and in tensor form

        C_ab = C^Born_ijkl + sigma_jl delta_ik,     (i, j) of mode a, (k, l) of mode b,

    with C^Born = (1/V) sum_contacts (df/dh + f/r) r^2 n_i n_j n_k n_l the Born term of the
    Lagrangian strain, and sigma the Cauchy stress (sigma = -P, negative under compression).

Stress-strain coefficients
    For the isotropic average the box constants are first turned into Wallace's stress-strain
    coefficients B_ijkl = d sigma_ij / d eps_kl under a symmetric strain (no rotation),
    symmetrized in (ij) <-> (kl):

        B_ijkl = C^Born_ijkl + (sigma_ik delta_jl + sigma_jk delta_il + sigma_il delta_jk
                 + sigma_jl delta_ik) / 2 - (sigma_ij delta_kl + sigma_kl delta_ij) / 2.

    An isotropic medium of Born Lame constants (lambda, mu) under a pressure p has B isotropic
    with shear modulus mu - p, which is also its simple-shear modulus C_44 and the modulus of
    its volume-preserving stretches; the box constants are not of isotropic form there
    (C_11 - C_12 = 2 mu - p, C_44 = mu - p), so the projection below is applied to B.

Isotropic shear modulus (Voigt average, engineering shear strains)
    G_iso = (B_11 + B_22 + B_33 - B_12 - B_13 - B_23 + 3 (B_44 + B_55 + B_66)) / 15

    (= mu for an isotropic C_11 = lambda + 2 mu, C_12 = lambda, C_44 = mu).

Directional moduli
    Simple shear: C_44, C_55, C_66 (tilts yz, xz, xy: d sigma / d gamma). Volume-preserving
    stretch of axis k, extension 1 + delta along k and 1 / sqrt(1 + delta) along the others, as
    ``analysis.statics`` makes it: G_k = (1 / (3 V)) d^2 U / d delta^2 (its G = 2 dU / (3
    delta^2 V)), which is

        G_k = (e_k^T C e_k + (3/4) (sigma_jj + sigma_ll)) / 3,   e_k = (1, -1/2, -1/2) (k first).
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Voigt order of the six strain modes and stress components.
VOIGT = ("xx", "yy", "zz", "yz", "xz", "xy")
#: (i, j) of each mode's E_a = e_i e_j^T.
MODES = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))

# layout of the compute's global vector (0-based; docs/plugin.md, "compute spg/elastic")
RELAXED = slice(0, 36)
AFFINE = slice(36, 72)
LAMBDA_MIN = 72
EIGEN_RESIDUAL = 73
EIGEN_TOLERANCE = 74
MEDIAN_STIFFNESS = 75
EIGEN_ITERATIONS = 76
SOLVER_ITERATIONS = 77
SOLVER_RESIDUAL = 78
STRESS = slice(79, 85)
RATTLERS = 85
CONTACTS = 86
VOLUME = 87
SIZE = 88


@dataclass(frozen=True)
class ElasticConstants:
    """Linear elasticity of one packing (compute spg/elastic).

    Attributes
    ----------
    affine, relaxed
        Box constants C_ab (E*), shape (6, 6), Voigt order xx yy zz yz xz xy: the energy's
        Hessian per volume in the six deformation modes with every atom moved affinely, and
        after relaxation (linear response, C^aff - Xi^T H^+ Xi / V).
    stress
        Elastic Cauchy stress sigma = -P (E*), shape (6,), Voigt order.
    volume
        Box volume (R^3).
    G_iso
        Isotropic (Voigt) shear modulus of the relaxed stress-strain coefficients (E*).
    stretch_moduli
        Relaxed moduli of the volume-preserving stretches of x, y, z (E*), shape (3,).
    shear_moduli
        Relaxed moduli of the simple shears yz, xz, xy (E*), shape (3,): C_44, C_55, C_66.
    lambda_min
        Lowest eigenvalue of the Hessian (E* R) with the translations and the rattlers' modes
        left out; NaN if it was not computed.
    eigen_residual
        |H y - lambda_min y| of its unit eigenvector y (E* R).
    eigen_tolerance
        Tolerance of that residual: eigentol x the median diagonal stiffness (E* R).
    stable
        lambda_min > eigen_tolerance: H is positive on the space left (a mechanically stable
        packing); False if lambda_min was not computed.
    solver_iterations, eigen_iterations
        MINRES iterations summed over the six solves, LOBPCG iterations.
    solver_residual
        Largest relative residual |Xi - H u| / |Xi| of the six solves.
    n_rattlers
        Atoms held fixed (rattlers, atoms without contacts).
    n_contacts
        Contacts.
    """

    affine: NDArray
    relaxed: NDArray
    stress: NDArray
    volume: float
    G_iso: float
    stretch_moduli: NDArray
    shear_moduli: NDArray
    lambda_min: float
    eigen_residual: float
    eigen_tolerance: float
    stable: bool
    solver_iterations: int
    eigen_iterations: int
    solver_residual: float
    n_rattlers: int
    n_contacts: int


def _stress_tensor(stress: ArrayLike) -> NDArray:
    """The symmetric 3x3 tensor of six Voigt components."""
    s = np.asarray(stress, dtype=float)
    if s.shape != (6,):
        raise ValueError(f"stress must have the 6 Voigt components, got shape {s.shape}")
    out = np.empty((3, 3))
    for a, (i, j) in enumerate(MODES):
        out[i, j] = out[j, i] = s[a]
    return out


def _check_voigt(c: ArrayLike) -> NDArray:
    c = np.asarray(c, dtype=float)
    if c.shape != (6, 6):
        raise ValueError(f"a Voigt matrix has shape (6, 6), got {c.shape}")
    return c


def born_constants(c: ArrayLike, stress: ArrayLike) -> NDArray:
    """The Born (Lagrangian-strain) constants of box constants ``c``.

    C^Born_ab = C_ab - sigma_jl delta_ik, (i, j) the indices of mode a and (k, l) of mode b.

    Parameters
    ----------
    c
        Box constants, shape (6, 6), Voigt order.
    stress
        Cauchy stress (Voigt order), shape (6,).

    Returns
    -------
    numpy.ndarray
        Shape (6, 6), symmetric with the full index symmetry of a pair Born term.
    """
    c = _check_voigt(c)
    s = _stress_tensor(stress)
    out = c.copy()
    for (a, (i, j)), (b, (k, m)) in itertools.product(enumerate(MODES), repeat=2):
        out[a, b] -= s[j, m] * (i == k)  # m is the l of the formula
    return out


def stress_strain_coefficients(c: ArrayLike, stress: ArrayLike) -> NDArray:
    """Wallace's stress-strain coefficients, symmetrized, of box constants ``c``.

    B_ijkl = C^Born_ijkl + (s_ik d_jl + s_jk d_il + s_il d_jk + s_jl d_ik) / 2
             - (s_ij d_kl + s_kl d_ij) / 2,

    with s the stress and d the Kronecker delta; B_ijkl eps_kl is the change of the Cauchy
    stress under a small symmetric strain eps (the normal-normal block symmetrized).

    Parameters
    ----------
    c
        Box constants, shape (6, 6), Voigt order.
    stress
        Cauchy stress (Voigt order), shape (6,).

    Returns
    -------
    numpy.ndarray
        Shape (6, 6), Voigt order, engineering shear strains.
    """
    born = born_constants(c, stress)
    s = _stress_tensor(stress)
    d = np.eye(3)
    out = born.copy()
    for (a, (i, j)), (b, (k, m)) in itertools.product(enumerate(MODES), repeat=2):
        # m is the l of the formula
        out[a, b] += 0.5 * (s[i, k] * d[j, m] + s[j, k] * d[i, m] + s[i, m] * d[j, k]
                            + s[j, m] * d[i, k]) - 0.5 * (s[i, j] * d[k, m] + s[k, m] * d[i, j])
    return out


def isotropic_shear_modulus(c: ArrayLike) -> float:
    """Voigt average of the shear modulus of a Voigt matrix (engineering shear strains).

    G = (C11 + C22 + C33 - C12 - C13 - C23 + 3 (C44 + C55 + C66)) / 15.
    """
    c = _check_voigt(c)
    return float((np.trace(c[:3, :3]) - c[0, 1] - c[0, 2] - c[1, 2]
                  + 3.0 * np.trace(c[3:, 3:])) / 15.0)


def stretch_moduli(c: ArrayLike, stress: ArrayLike) -> NDArray:
    """Moduli of the volume-preserving stretches of x, y and z.

    G_k = (e_k^T C e_k + (3/4) (sigma_jj + sigma_ll)) / 3 with e_k = 1 at k and -1/2 at the
    two other axes j, l: (1 / (3 V)) d^2 U / d delta^2 for the extension ratio 1 + delta
    along k and 1 / sqrt(1 + delta) along j and l (the stretch of ``analysis.statics``).

    Returns
    -------
    numpy.ndarray
        Shape (3,) (E*).
    """
    c = _check_voigt(c)
    s = np.asarray(stress, dtype=float)
    out = np.empty(3)
    for k in range(3):
        e = np.full(3, -0.5)
        e[k] = 1.0
        others = [m for m in range(3) if m != k]
        out[k] = (e @ c[:3, :3] @ e + 0.75 * s[others].sum()) / 3.0
    return out


def from_vector(vector: ArrayLike) -> ElasticConstants:
    """The :class:`ElasticConstants` of the compute's global vector (88 values)."""
    v = np.asarray(vector, dtype=float)
    if v.shape != (SIZE,):
        raise ValueError(f"compute spg/elastic gives {SIZE} values, got shape {v.shape}")
    relaxed = v[RELAXED].reshape(6, 6).copy()
    stress = v[STRESS].copy()
    lam, tol = float(v[LAMBDA_MIN]), float(v[EIGEN_TOLERANCE])
    return ElasticConstants(
        affine=v[AFFINE].reshape(6, 6).copy(),
        relaxed=relaxed,
        stress=stress,
        volume=float(v[VOLUME]),
        G_iso=isotropic_shear_modulus(stress_strain_coefficients(relaxed, stress)),
        stretch_moduli=stretch_moduli(relaxed, stress),
        shear_moduli=np.diag(relaxed)[3:].copy(),
        lambda_min=lam,
        eigen_residual=float(v[EIGEN_RESIDUAL]),
        eigen_tolerance=tol,
        stable=bool(lam > tol),
        solver_iterations=int(v[SOLVER_ITERATIONS]),
        eigen_iterations=int(v[EIGEN_ITERATIONS]),
        solver_residual=float(v[SOLVER_RESIDUAL]),
        n_rattlers=int(v[RATTLERS]),
        n_contacts=int(round(v[CONTACTS])),
    )


def elastic_constants(
    lmp,
    *,
    tolerance: float = 1e-10,
    eigentol: float = 1e-8,
    rattlers: int = 4,
    maxiter: int = 100000,
    eigen: bool = True,
    compute_id: str | None = None,
) -> ElasticConstants:
    """Elastic constants and stability of the configuration held by ``lmp``.

    Runs `compute spg/elastic` on the current configuration (after a `run 0`, so that the
    neighbour list and the ghost atoms are current). The packing should be at mechanical
    equilibrium (relaxed by `minimize`): the relaxed constants are the linear response about a
    force-balanced state.

    Parameters
    ----------
    lmp
        An open LAMMPS instance (:func:`analysis.lammps_plugin.open_lammps`) holding a sphere
        packing under `pair_style spg`, with an atom map.
    tolerance
        Relative residual of the six linear solves (in the preconditioner's norm).
    eigentol
        Residual of the lowest eigenpair relative to the median diagonal stiffness.
    rattlers
        Atoms with fewer contacts than this among the others (removed recursively) are held
        fixed; 0 holds fixed only the atoms without contacts.
    maxiter
        Iterations of each solve and of the eigenvalue search.
    eigen
        False skips the lowest eigenvalue (lambda_min is then NaN and ``stable`` False).
    compute_id
        Leave the compute defined under this ID (its per-atom array holds the eigenvector,
        docs/plugin.md); by default a temporary compute is removed afterwards.

    Returns
    -------
    ElasticConstants
    """
    cid = compute_id if compute_id is not None else "spg_elastic_tmp"
    lmp.command(
        f"compute {cid} all spg/elastic tolerance {tolerance!r} eigentol {eigentol!r} "
        f"rattlers {int(rattlers)} maxiter {int(maxiter)} eigen {'yes' if eigen else 'no'}")
    try:
        lmp.command("run 0 post no")
        vector = np.array(lmp.numpy.extract_compute(cid, 0, 1), dtype=float)[:SIZE].copy()
    finally:
        if compute_id is None:
            lmp.command(f"uncompute {cid}")
    return from_vector(vector)


def to_record(constants: ElasticConstants) -> dict[str, Any]:
    """``constants`` as a JSON-able record (matrices as nested lists, Voigt order), the statics'
    ``elastic.json``; :func:`from_record` reads it back."""
    record = asdict(constants)
    return {key: value.tolist() if isinstance(value, np.ndarray) else value
            for key, value in record.items()}


def from_record(record: dict[str, Any]) -> ElasticConstants:
    """The :class:`ElasticConstants` of a record written by :func:`to_record`."""
    arrays = {"affine", "relaxed", "stress", "stretch_moduli", "shear_moduli"}
    return ElasticConstants(**{key: np.asarray(value, dtype=float) if key in arrays else value
                               for key, value in record.items()})

