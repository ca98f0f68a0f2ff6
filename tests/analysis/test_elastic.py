"""Conventions of analysis.elastic, checked on a hyperelastic medium with a known energy.

The medium's energy per reference volume is u(F) = sigma0 : eta + eta : C / 2 with the
Lagrangian strain eta = (F^T F - I) / 2, C the Born constants and sigma0 the pre-stress (the
expansion of any energy about a stressed state to second order in eta). Its box constants
(the Hessian of u in the six deformation modes x -> (I + eps E_a) x), its Cauchy stress
sigma(F) = F S F^T / det F with S = sigma0 + C : eta, and its energy along the statics
stretch are all evaluated numerically here, independently of the formulas of
analysis.elastic, which must recover them.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from analysis import elastic

MODES = elastic.MODES


def isotropic(lam: float, mu: float) -> NDArray:
    """Voigt matrix of an isotropic medium of Lame constants (lam, mu)."""
    c = np.zeros((6, 6))
    c[:3, :3] = lam
    c[range(3), range(3)] = lam + 2.0 * mu
    c[range(3, 6), range(3, 6)] = mu
    return c


def tensor(c: NDArray) -> NDArray:
    """The fourth-order tensor C_ijkl of a Voigt matrix (engineering shear strains)."""
    index = {}
    for a, (i, j) in enumerate(MODES):
        index[i, j] = index[j, i] = a
    out = np.zeros((3, 3, 3, 3))
    for i, j, k, m in np.ndindex(3, 3, 3, 3):
        out[i, j, k, m] = c[index[i, j], index[k, m]]
    return out


def voigt(s: NDArray) -> NDArray:
    """The six Voigt components of a symmetric 3x3 tensor."""
    return np.array([s[i, j] for i, j in MODES])


class Medium:
    """u(F) = sigma0 : eta + eta : C : eta / 2 per reference volume."""

    def __init__(self, born: NDArray, sigma0: NDArray) -> None:
        self.c = tensor(born)
        self.sigma0 = sigma0

    def strain(self, f: NDArray) -> NDArray:
        return 0.5 * (f.T @ f - np.eye(3))

    def energy(self, f: NDArray) -> float:
        eta = self.strain(f)
        return float(np.sum(self.sigma0 * eta) + 0.5 * np.einsum("ij,ijkl,kl", eta, self.c, eta))

    def cauchy(self, f: NDArray) -> NDArray:
        s = self.sigma0 + np.einsum("ijkl,kl->ij", self.c, self.strain(f))
        return f @ s @ f.T / np.linalg.det(f)

    def box_constants(self, step: float = 1e-4) -> NDArray:
        """Second differences of u in the modes E_a (u is a quartic: they are exact to
        round-off plus step^2 times its fourth derivative)."""
        e = [np.zeros((3, 3)) for _ in range(6)]
        for a, ij in enumerate(MODES):
            e[a][ij] = step
        u = self.energy
        out = np.zeros((6, 6))
        for a in range(6):
            for b in range(6):
                out[a, b] = (u(np.eye(3) + e[a] + e[b]) - u(np.eye(3) + e[a] - e[b])
                             - u(np.eye(3) - e[a] + e[b]) + u(np.eye(3) - e[a] - e[b])) / (
                                 4.0 * step * step)
        return out

    def stress_strain(self, step: float = 1e-6) -> NDArray:
        """d sigma_a / d gamma_b under the symmetric strain of engineering components gamma."""
        out = np.zeros((6, 6))
        for b, (i, j) in enumerate(MODES):
            eps = np.zeros((3, 3))
            eps[i, j] += 0.5 * step
            eps[j, i] += 0.5 * step
            out[:, b] = voigt(self.cauchy(np.eye(3) + eps) - self.cauchy(np.eye(3) - eps)) / (
                2.0 * step)
        return out


def test_isotropic_medium_under_pressure() -> None:
    """Born constants (lam, mu) = (0.3, 0.1) under pressure p = 0.02 (sigma0 = -p I).

    The box constants are not of isotropic form (C_11 - C_12 = 2 mu - p but C_44 = mu - p), so
    their Voigt average is mu - 0.8 p; the stress-strain coefficients are isotropic with
    (lam + p, mu - p), and G_iso, the three simple-shear moduli and the three stretch moduli
    are all mu - p, as is the energy's curvature along the statics stretch.
    """
    lam, mu, p = 0.3, 0.1, 0.02
    medium = Medium(isotropic(lam, mu), -p * np.eye(3))
    c = medium.box_constants()
    stress = voigt(medium.sigma0)
    np.testing.assert_allclose(c[0, 0] - c[0, 1], 2.0 * mu - p, rtol=1e-6)
    np.testing.assert_allclose(np.diag(c)[3:], mu - p, rtol=1e-6)
    assert elastic.isotropic_shear_modulus(c) == pytest.approx(mu - 0.8 * p, rel=1e-6)
    np.testing.assert_allclose(elastic.born_constants(c, stress), isotropic(lam, mu), atol=1e-8)
    b = elastic.stress_strain_coefficients(c, stress)
    np.testing.assert_allclose(b, isotropic(lam + p, mu - p), atol=1e-8)
    np.testing.assert_allclose(b, medium.stress_strain(), atol=1e-8)
    assert elastic.isotropic_shear_modulus(b) == pytest.approx(mu - p, rel=1e-6)
    np.testing.assert_allclose(elastic.stretch_moduli(c, stress), mu - p, rtol=1e-6)
    # the statics stretch: G = (1 / 3) d^2 u / d delta^2 (its 2 dU / (3 delta^2 V))
    d = 1e-4
    stretch = [medium.energy(np.diag([1.0 + s, (1.0 + s) ** -0.5, (1.0 + s) ** -0.5]))
               for s in (d, 0.0, -d)]
    curvature = (stretch[0] - 2.0 * stretch[1] + stretch[2]) / (d * d)
    assert curvature / 3.0 == pytest.approx(mu - p, rel=1e-6)


def test_anisotropic_medium_and_stress(rng: np.random.Generator) -> None:
    """A random positive definite Born matrix with full index symmetry (a pair Born term,
    sum of n n n n) under an anisotropic stress: born_constants recovers it from the box
    constants, stress_strain_coefficients is the symmetric part of d sigma / d gamma, and
    each stretch modulus is the energy's curvature along that axis's statics stretch."""
    normals = rng.normal(size=(40, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    weights = rng.uniform(0.5, 1.5, len(normals))
    born = np.zeros((6, 6))
    for w, n in zip(weights, normals, strict=True):
        nn = np.array([n[i] * n[j] for i, j in MODES])
        born += w * np.outer(nn, nn)
    s = rng.normal(scale=0.05, size=(3, 3))
    sigma0 = 0.5 * (s + s.T) - 0.1 * np.eye(3)
    medium = Medium(born, sigma0)
    c = medium.box_constants()
    stress = voigt(sigma0)
    np.testing.assert_allclose(elastic.born_constants(c, stress), born, atol=1e-8)
    fd = medium.stress_strain()
    np.testing.assert_allclose(elastic.stress_strain_coefficients(c, stress),
                               0.5 * (fd + fd.T), atol=1e-8)
    assert np.abs(fd - fd.T).max() > 1e-3  # B itself is not symmetric under this stress
    d = 1e-4
    for k in range(3):
        def along(s: float, k: int = k) -> float:
            diag = np.full(3, (1.0 + s) ** -0.5)
            diag[k] = 1.0 + s
            return medium.energy(np.diag(diag))
        curvature = (along(d) - 2.0 * along(0.0) + along(-d)) / (d * d)
        assert elastic.stretch_moduli(c, stress)[k] == pytest.approx(curvature / 3.0, rel=1e-6)


def test_voigt_average_of_a_cubic_crystal() -> None:
    """For cubic symmetry the formula reduces to (C11 - C12 + 3 C44) / 5."""
    c = np.zeros((6, 6))
    c[:3, :3] = 0.7
    c[range(3), range(3)] = 1.3
    c[range(3, 6), range(3, 6)] = 0.4
    assert elastic.isotropic_shear_modulus(c) == pytest.approx((1.3 - 0.7 + 3 * 0.4) / 5)


def test_from_vector_reads_the_documented_layout() -> None:
    """The compute's vector: relaxed then affine constants (row-major), lambda_min and its
    tolerance, iteration counts, stress, rattlers, contacts, volume."""
    v = np.zeros(elastic.SIZE)
    relaxed = isotropic(0.3, 0.1)
    v[elastic.RELAXED] = relaxed.ravel()
    v[elastic.AFFINE] = 2.0 * relaxed.ravel()
    v[elastic.LAMBDA_MIN], v[elastic.EIGEN_TOLERANCE] = 1e-3, 1e-8
    v[elastic.SOLVER_ITERATIONS], v[elastic.EIGEN_ITERATIONS] = 120, 58
    v[elastic.RATTLERS], v[elastic.CONTACTS], v[elastic.VOLUME] = 3, 296, 368.9
    result = elastic.from_vector(v)
    np.testing.assert_array_equal(result.relaxed, relaxed)
    np.testing.assert_array_equal(result.affine, 2.0 * relaxed)
    assert result.G_iso == pytest.approx(0.1)
    np.testing.assert_allclose(result.shear_moduli, 0.1)
    assert result.stable and result.lambda_min == 1e-3
    assert (result.solver_iterations, result.eigen_iterations) == (120, 58)
    assert (result.n_rattlers, result.n_contacts, result.volume) == (3, 296, 368.9)
    v[elastic.LAMBDA_MIN] = 1e-9  # below the tolerance: not certified stable
    assert not elastic.from_vector(v).stable
    v[elastic.LAMBDA_MIN] = np.nan
    assert not elastic.from_vector(v).stable
    with pytest.raises(ValueError, match="88 values"):
        elastic.from_vector(v[:72])
