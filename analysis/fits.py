"""Non-linear least-squares fits of the statics (versus phi) and of the flow curves.

Every fit returns a :class:`FitResult`: parameters, covariance, 95% confidence intervals from
the t distribution with n - p degrees of freedom, and the reduced chi-square.

Weighting: with ``sigma`` (standard deviations of y, shape (n,)) the residuals are
(f - y) / sigma and the covariance is taken as absolute, (J^T J)^-1 (``absolute_sigma=True`` in
scipy's terms), widened by the Birge ratio where the points scatter beyond their errors:
cov = (J^T J)^-1 max(chi2_red, 1) (``FitResult.birge`` = sqrt(max(chi2_red, 1))); the phi fits
also accept ``absolute_sigma=False`` for relative weights, the covariance then being scaled by
chi2_red; without ``sigma`` the fit is unweighted and the covariance is scaled by the residual
variance s^2 = sum (f - y)^2 / (n - p), which is then what ``chi2_red`` reports. The master
fits can instead add a collapse scatter to every point's error, fitted so that chi2_red = 1
(:func:`fit_master_curve`, ``scatter``). The 95% intervals use the t quantile with n - p
degrees of freedom in every case; with exactly known sigma this is conservative (a normal
quantile would do), with sigma estimated from a few seeds it is the safer choice.

Models (x is phi for the statics, the shear rate or the reduced rate for the flow curves)

======================  =======================================  ===============================
model                   formula                                  parameters (``names``)
======================  =======================================  ===============================
``phi_power_law``       y = prefactor (phi - phi_c)^exponent     prefactor, phi_c, exponent
``contacts``            y = Z_c + prefactor (phi - phi_c)^expo.  Z_c, prefactor, phi_c, exponent
``overlap``             y = prefactor (phi - phi_c)              prefactor, phi_c
``herschel_bulkley``    y = yield + k rate^m                     yield, k, m
``master_curve``        y = offset + k x^m                       offset, k, m
======================  =======================================  ===============================

Parameters held fixed (an exponent, Z_c, phi_c, the yield value or the offset) are left out of
``names`` and kept in ``FitResult.fixed``. In the paper's notation: G = G0 (phi - phi_c)^gamma
(prefactor = G0, exponent = gamma), Z - Z_c = Z0 (phi - phi_c)^zeta, eps = eps0 (phi - phi_c).

Bounds: prefactor > 0, 0 <= phi_c < min(phi), 0 < exponent < 20 (zeta < 5), 0 <= Z_c <= min(Z);
yield >= 0 (a free offset likewise), k > 0, 0 < m < 2. The intervals are symmetric
(estimate +- t stderr) and are not clipped at the bounds. A parameter whose optimum lies on a
bound (the cost would still fall beyond it) is listed in ``FitResult.at_bound``: its value is
the bound, not an estimate, and its interval is not a confidence interval.

Initial guesses come from a profile over a grid of the non-linear parameters, each grid point
solved by (non-negative) linear least squares, which makes the fits robust with as few as one
more point than parameters.

Herschel-Bulkley fits are carried out with k_ref = k x_ref^m, x_ref the geometric mean of the
rates, which decorrelates k and m; the covariance of (yield, k, m) follows by the delta method.
A yield value held at a measured value (the quasi-static yield stress) can carry its standard
error, propagated into k and m by refitting at the held value +- its error
(:func:`fit_herschel_bulkley`, ``yield_fixed_err``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy import optimize, stats

from analysis.errors import FitError, TooFewPointsError, require_finite

#: Experimental microgel master curve (offset, k, m): sigma/sigma_y = 1 + 150 (gdot eta_s/G)^0.45.
EXPERIMENTAL_MICROGEL: tuple[float, float, float] = (1.0, 150.0, 0.45)

_TINY = 1e-12


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


def _frozen(array: Any) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class FitResult:
    """Result of a least-squares fit.

    Attributes
    ----------
    model : str
        Model name (see the module docstring).
    names : tuple of str
        Names of the free parameters, in the order of ``params``.
    params : numpy.ndarray
        Shape (p,): best-fit values.
    cov : numpy.ndarray
        Shape (p, p): covariance (NaN when the Jacobian is singular).
    ci95 : numpy.ndarray
        Shape (p, 2): 95% confidence intervals (lower, upper).
    n_points : int
        Data points fitted.
    chi2_red : float
        sum(residual^2) / (n - p): the reduced chi-square when weighted, the residual variance
        (units of y^2) when not.
    fixed : mapping
        Parameters held fixed, name -> value.
    weighted : bool
        Whether standard deviations were given.
    fixed_err : mapping
        Standard errors of held parameters whose uncertainty was propagated into ``cov``
        (e.g. a yield value held at a measured value), name -> standard error.
    at_bound : mapping
        Free parameters pinned at a bound of the fit, name -> ``"lower"`` or ``"upper"``:
        the optimum is on the bound and the unconstrained optimum lies beyond it (their
        intervals are then not meaningful as confidence intervals).
    birge : float
        Factor sqrt(max(chi2_red, 1)) by which the standard errors of a weighted fit were
        widened (the Birge ratio where the points scatter beyond their errors; 1 otherwise,
        and for unweighted or relatively weighted fits, whose covariance is scaled by
        chi2_red anyway).
    scatter : float
        Collapse scatter s added in quadrature to every point's error (sqrt(sigma_i^2 + s^2),
        or sqrt(sigma_i^2 + (s f_i)^2) relative to the fitted curve f), fitted so that
        chi2_red = 1 (:func:`fit_master_curve` with ``scatter``); 0 otherwise.
    chi2_red_errors : float
        The reduced chi-square of the fitted curve with the points' own errors alone (equal
        to ``chi2_red`` without a scatter term).
    """

    model: str
    names: tuple[str, ...]
    params: np.ndarray
    cov: np.ndarray
    ci95: np.ndarray
    n_points: int
    chi2_red: float
    fixed: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    weighted: bool = False
    fixed_err: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    at_bound: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    birge: float = 1.0
    scatter: float = 0.0
    chi2_red_errors: float = float("nan")

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "params", _frozen(self.params))
        object.__setattr__(self, "cov", _frozen(self.cov))
        object.__setattr__(self, "ci95", _frozen(self.ci95))
        object.__setattr__(self, "fixed", MappingProxyType(dict(self.fixed)))
        object.__setattr__(self, "fixed_err", MappingProxyType(dict(self.fixed_err)))
        object.__setattr__(self, "at_bound", MappingProxyType(dict(self.at_bound)))

    @property
    def stderr(self) -> np.ndarray:
        """Shape (p,): standard errors sqrt(diag(cov))."""
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    @property
    def dof(self) -> int:
        """Residual degrees of freedom n - p."""
        return self.n_points - len(self.names)

    def get(self, name: str) -> float:
        """Value of a free or fixed parameter.

        Raises
        ------
        KeyError
            No parameter of that name.
        """
        if name in self.names:
            return float(self.params[self.names.index(name)])
        if name in self.fixed:
            return float(self.fixed[name])
        raise KeyError(f"{self.model} has no parameter {name!r}; it has "
                       f"{list(self.names) + list(self.fixed)}")

    def interval(self, name: str) -> tuple[float, float]:
        """95% interval of a free parameter; (NaN, NaN) for a fixed one."""
        if name in self.names:
            lo, hi = self.ci95[self.names.index(name)]
            return float(lo), float(hi)
        self.get(name)  # raises KeyError for unknown names
        return float("nan"), float("nan")

    def as_dict(self) -> dict[str, Any]:
        """Flat record: model, n_points, chi2_red, weighted, birge, scatter, chi2_red_errors,
        and for every parameter (free and
        fixed, in model order) ``name``, ``name_lo``, ``name_hi``, ``name_stderr`` (NaN
        intervals for fixed ones, and NaN errors unless given in ``fixed_err``), plus ``fixed``
        and ``at_bound`` (comma-separated names)."""
        out: dict[str, Any] = {
            "model": self.model,
            "n_points": self.n_points,
            "chi2_red": self.chi2_red,
            "weighted": self.weighted,
            "fixed": ",".join(self.fixed),
            "at_bound": ",".join(self.at_bound),
            "birge": self.birge,
            "scatter": self.scatter,
            "chi2_red_errors": self.chi2_red_errors,
        }
        errors = self.stderr
        for name in MODELS[self.model].names:
            if name in self.names:
                i = self.names.index(name)
                out[name] = float(self.params[i])
                out[f"{name}_lo"] = float(self.ci95[i, 0])
                out[f"{name}_hi"] = float(self.ci95[i, 1])
                out[f"{name}_stderr"] = float(errors[i])
            elif name in self.fixed:
                out[name] = float(self.fixed[name])
                out[f"{name}_lo"] = out[f"{name}_hi"] = float("nan")
                out[f"{name}_stderr"] = float(self.fixed_err.get(name, float("nan")))
        return out

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The fitted curve at ``x`` (below phi_c the phi laws give their phi_c limit)."""
        spec = MODELS[self.model]
        full = np.array([self.get(name) for name in spec.names])
        value, _ = spec.function(np.asarray(x, dtype=float), full)
        return value


# --------------------------------------------------------------------------------------------
# Models: value and Jacobian with respect to the full parameter vector
# --------------------------------------------------------------------------------------------

Evaluator = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class _Model:
    names: tuple[str, ...]
    function: Evaluator


def _power(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    prefactor, phi_c, exponent = p
    t = np.clip(x - phi_c, _TINY, None)
    tg = t**exponent
    value = prefactor * tg
    jac = np.column_stack((tg, -prefactor * exponent * tg / t, value * np.log(t)))
    return np.where(x > phi_c, value, 0.0), jac


def _contacts(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    value, jac = _power(x, p[1:])
    return p[0] + value, np.column_stack((np.ones_like(x), jac))


def _overlap(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    prefactor, phi_c = p
    t = x - phi_c
    return prefactor * t, np.column_stack((t, np.full_like(x, -prefactor)))


def _offset_power(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    offset, k, m = p
    xm = np.clip(x, _TINY, None) ** m
    return offset + k * xm, np.column_stack((np.ones_like(x), xm, k * xm * np.log(
        np.clip(x, _TINY, None))))


MODELS: Mapping[str, _Model] = MappingProxyType(
    {
        "phi_power_law": _Model(("prefactor", "phi_c", "exponent"), _power),
        "contacts": _Model(("Z_c", "prefactor", "phi_c", "exponent"), _contacts),
        "overlap": _Model(("prefactor", "phi_c"), _overlap),
        "herschel_bulkley": _Model(("yield", "k", "m"), _offset_power),
        "master_curve": _Model(("yield", "k", "m"), _offset_power),
    }
)


# --------------------------------------------------------------------------------------------
# Input checks and the generic least-squares driver
# --------------------------------------------------------------------------------------------


def _prepare(
    x: Any, y: Any, sigma: Any, n_params: int, model: str, x_name: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        shapes = {x_name: x.shape, "y": y.shape}
        raise ValueError(f"shapes {shapes} do not satisfy: {x_name} and y of shape (n,)")
    require_finite(x, x_name)
    require_finite(y, "y")
    s = None
    if sigma is not None:
        s = np.asarray(sigma, dtype=float)
        if s.shape != x.shape:
            shapes = {x_name: x.shape, "sigma": s.shape}
            raise ValueError(f"shapes {shapes} do not satisfy: sigma of shape (n,)")
        bad = np.flatnonzero(~(np.isfinite(s) & (s > 0)))
        if bad.size:
            raise FitError("sigma must be positive and finite; bad entries "
                           f"{s[bad][:10].tolist()} at {bad[:10].tolist()}")
    if x.size < n_params + 1:
        raise TooFewPointsError(int(x.size), n_params, model)
    return x, y, s


def _weights(y: np.ndarray, sigma: np.ndarray | None) -> np.ndarray:
    return np.ones_like(y) if sigma is None else 1.0 / sigma


def _run(
    model: str,
    x: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None,
    function: Evaluator,
    free: list[int],
    full0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    public: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
    absolute_sigma: bool = True,
) -> FitResult:
    """Fit the free entries ``free`` of the full parameter vector, starting from ``full0``.

    ``public`` maps the internal full vector to the reported one and returns its Jacobian
    (delta method for the covariance); identity by default.
    """
    w = _weights(y, sigma)
    full = np.array(full0, dtype=float)
    p0 = full[free]
    lo, hi = lower[free], upper[free]
    span = np.where(np.isfinite(hi - lo), hi - lo, np.abs(p0) + 1.0)
    p0 = np.clip(p0, lo + 1e-9 * span, hi - 1e-9 * span)

    def residual(p: np.ndarray) -> np.ndarray:
        full[free] = p
        value, _ = function(x, full)
        return (value - y) * w

    def jacobian(p: np.ndarray) -> np.ndarray:
        full[free] = p
        _, jac = function(x, full)
        return jac[:, free] * w[:, None]

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        solution = optimize.least_squares(
            residual, p0, jac=jacobian, bounds=(lo, hi), method="trf", x_scale="jac",
            max_nfev=2000 * (len(free) + 1),
        )
    if solution.status <= 0 or not np.all(np.isfinite(solution.x)):
        raise FitError(f"{model}: least squares did not converge: {solution.message}")
    p = solution.x
    full[free] = p
    n, k = y.size, len(free)
    dof = n - k
    chi2 = float(np.sum(residual(p) ** 2))
    chi2_red = chi2 / dof
    jac = jacobian(p)
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    if singular.size and singular.min() > singular.max() * 1e-12:
        cov_free = (vt.T / singular**2) @ vt
        if sigma is None or not absolute_sigma:
            cov_free = cov_free * chi2_red
        else:  # Birge: points that scatter beyond their errors widen the intervals
            cov_free = cov_free * max(chi2_red, 1.0)
    else:
        cov_free = np.full((k, k), np.nan)
    cov_full = np.zeros((full.size, full.size))
    cov_full[np.ix_(free, free)] = cov_free
    if public is not None:
        full_pub, transform = public(full)
        cov_full = transform @ cov_full @ transform.T
    else:
        full_pub = full.copy()
    params = full_pub[free]
    cov = cov_full[np.ix_(free, free)]
    stderr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    stderr = np.where(np.isfinite(np.diag(cov)), stderr, np.nan)
    half = stats.t.ppf(0.975, dof) * stderr
    names_all = MODELS[model].names
    fixed = {names_all[i]: float(full_pub[i]) for i in range(full.size) if i not in free}
    at_bound = _pinned(p, lo, hi, jac, residual(p), solution.active_mask)
    return FitResult(
        model=model,
        names=tuple(names_all[i] for i in free),
        params=params,
        cov=cov,
        ci95=np.column_stack((params - half, params + half)),
        n_points=n,
        chi2_red=chi2_red,
        fixed=fixed,
        weighted=sigma is not None,
        at_bound={names_all[free[i]]: side for i, side in at_bound.items()},
        birge=(float(np.sqrt(max(chi2_red, 1.0))) if sigma is not None and absolute_sigma
               else 1.0),
        chi2_red_errors=chi2_red,
    )


def _pinned(p: np.ndarray, lo: np.ndarray, hi: np.ndarray, jac: np.ndarray,
            residual: np.ndarray, active: np.ndarray) -> dict[int, str]:
    """Free parameters (by position) pinned at a bound: the optimiser reports the bound as
    active, or a Newton step in that parameter alone, -g_i / H_ii with g = J^T r and
    H = J^T J, crosses it (the cost still falls beyond the bound: the Karush-Kuhn-Tucker
    condition of a pinned parameter; at an interior optimum g = 0)."""
    curvature = np.sum(jac**2, axis=0)
    gradient = jac.T @ residual
    step = np.where(curvature > 0, -gradient / np.where(curvature > 0, curvature, 1.0), 0.0)
    out: dict[int, str] = {}
    for i in range(p.size):
        if active[i] < 0 or (np.isfinite(lo[i]) and p[i] + step[i] < lo[i]):
            out[i] = "lower"
        elif active[i] > 0 or (np.isfinite(hi[i]) and p[i] + step[i] > hi[i]):
            out[i] = "upper"
    return out


def _weighted_lstsq(design: np.ndarray, y: np.ndarray, w: np.ndarray,
                    nonnegative: bool) -> tuple[np.ndarray, float]:
    a = design * w[:, None]
    b = y * w
    if nonnegative:
        coef, norm = optimize.nnls(a, b)
        return coef, float(norm**2)
    coef, _, _, _ = np.linalg.lstsq(a, b, rcond=None)
    return coef, float(np.sum((a @ coef - b) ** 2))


# --------------------------------------------------------------------------------------------
# Fits versus volume fraction
# --------------------------------------------------------------------------------------------


def _check_phi_c(phi: np.ndarray, phi_c: float | None) -> None:
    if phi_c is not None:
        require_finite(phi_c, "phi_c")
        below = phi[phi <= phi_c]
        if below.size:
            raise FitError(f"volume fractions {below.tolist()} are not above "
                           f"phi_c = {float(phi_c)}")


def _phi_c_grid(phi: np.ndarray, n: int = 120) -> np.ndarray:
    top = phi.min() - 1e-4 * max(phi.min(), 1e-3)
    bottom = max(0.0, phi.min() - 1.0)
    return np.linspace(bottom, top, n)


def fit_phi_power_law(
    phi: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None = None,
    exponent: float | None = None,
    phi_c: float | None = None,
    absolute_sigma: bool = True,
) -> FitResult:
    """Fit y = prefactor (phi - phi_c)^exponent, e.g. G = G0 (phi - phi_c)^gamma.

    Parameters
    ----------
    phi
        Shape (n,): volume fractions.
    y
        Shape (n,): the quantity (e.g. G in E*).
    sigma
        Shape (n,): standard deviations of y, or None for an unweighted fit.
    exponent
        Hold the exponent fixed (e.g. n - 1/2 for G with force exponent n).
    phi_c
        Hold the critical volume fraction fixed.
    absolute_sigma
        True: ``sigma`` are absolute standard deviations. False: only relative weights (e.g.
        sigma = y for a constant relative error); the covariance is then scaled by chi2_red.

    Returns
    -------
    FitResult
        Model ``phi_power_law``; free parameters among (prefactor, phi_c, exponent).

    Raises
    ------
    TooFewPointsError
        Fewer than p + 1 points.
    FitError
        Non-positive or non-finite sigma, a volume fraction at or below a fixed ``phi_c``,
        or an optimiser that failed.
    ValueError
        NaN or inf data, mismatched shapes, a non-finite ``phi_c``.
    """
    free = [0] + ([1] if phi_c is None else []) + ([2] if exponent is None else [])
    phi, y, s = _prepare(phi, y, sigma, len(free), "phi_power_law", "phi")
    _check_phi_c(phi, phi_c)
    w = _weights(y, s)
    best: tuple[float, np.ndarray] | None = None
    grid = _phi_c_grid(phi) if phi_c is None else np.array([phi_c])
    positive = y > 0
    for pc in grid:
        t = phi - pc
        if exponent is None:
            if positive.sum() >= 2 and np.ptp(np.log(t[positive])) > 0:
                slope, intercept = np.polyfit(np.log(t[positive]), np.log(y[positive]), 1)
                gamma = float(np.clip(slope, 0.05, 19.0))
            else:
                gamma = 1.0
        else:
            gamma = float(exponent)
        coef, cost = _weighted_lstsq((t**gamma)[:, None], y, w, nonnegative=True)
        if best is None or cost < best[0]:
            best = (cost, np.array([max(coef[0], _TINY), pc, gamma]))
    assert best is not None
    upper_phi_c = phi.min() - 1e-9
    lower = np.array([0.0, 0.0, 0.0])
    upper = np.array([np.inf, upper_phi_c, 20.0])
    return _run("phi_power_law", phi, y, s, _power, free, best[1], lower, upper,
                absolute_sigma=absolute_sigma)


def fit_contacts(
    phi: np.ndarray,
    Z: np.ndarray,
    sigma: np.ndarray | None = None,
    Z_c: float | None = None,
    phi_c: float | None = None,
    absolute_sigma: bool = True,
) -> FitResult:
    """Fit Z = Z_c + prefactor (phi - phi_c)^exponent (Z - Z_c = Z0 (phi - phi_c)^zeta).

    Parameters
    ----------
    phi
        Shape (n,): volume fractions.
    Z
        Shape (n,): contact numbers.
    sigma
        Shape (n,): standard deviations of Z, or None.
    Z_c
        Hold Z_c fixed (e.g. 6, the isostatic value of frictionless spheres); free by default
        (then four free parameters need at least five points).
    phi_c
        Hold phi_c fixed.
    absolute_sigma
        As for :func:`fit_phi_power_law`.

    Returns
    -------
    FitResult
        Model ``contacts``; free parameters among (Z_c, prefactor, phi_c, exponent).

    Raises
    ------
    TooFewPointsError, FitError, ValueError
        As for :func:`fit_phi_power_law`.
    """
    free = ([0] if Z_c is None else []) + [1] + ([2] if phi_c is None else []) + [3]
    phi, Z, s = _prepare(phi, Z, sigma, len(free), "contacts", "phi")
    _check_phi_c(phi, phi_c)
    w = _weights(Z, s)
    grid = _phi_c_grid(phi, 60) if phi_c is None else np.array([phi_c])
    best: tuple[float, np.ndarray] | None = None
    for pc in grid:
        t = phi - pc
        for zeta in np.linspace(0.1, 2.0, 20):
            tz = t**zeta
            if Z_c is None:
                coef, cost = _weighted_lstsq(np.column_stack((np.ones_like(t), tz)), Z, w, False)
                zc, z0 = coef
            else:
                coef, cost = _weighted_lstsq(tz[:, None], Z - Z_c, w, True)
                zc, z0 = Z_c, coef[0]
            if z0 <= 0:
                continue
            if best is None or cost < best[0]:
                best = (cost, np.array([zc, z0, pc, zeta]))
    if best is None:  # Z does not grow with phi: start flat and let the optimiser decide
        best = (np.inf, np.array([Z_c if Z_c is not None else Z.min(), _TINY, grid[-1], 0.5]))
    lower = np.array([0.0, 0.0, 0.0, 0.0])
    upper = np.array([max(Z.min(), _TINY), np.inf, phi.min() - 1e-9, 5.0])
    if Z_c is None:
        best[1][0] = float(np.clip(best[1][0], 0.0, Z.min()))
    return _run("contacts", phi, Z, s, _contacts, free, best[1], lower, upper,
                absolute_sigma=absolute_sigma)


def fit_overlap(
    phi: np.ndarray,
    eps: np.ndarray,
    sigma: np.ndarray | None = None,
    phi_c: float | None = None,
    absolute_sigma: bool = True,
) -> FitResult:
    """Fit eps = prefactor (phi - phi_c) (eps = eps0 (phi - phi_c)): a straight line.

    Parameters
    ----------
    phi
        Shape (n,): volume fractions.
    eps
        Shape (n,): mean dimensionless overlaps.
    sigma
        Shape (n,): standard deviations of eps, or None.
    phi_c
        Hold phi_c fixed.
    absolute_sigma
        As for :func:`fit_phi_power_law`.

    Returns
    -------
    FitResult
        Model ``overlap``; free parameters (prefactor, phi_c) or (prefactor,).
    """
    free = [0] + ([1] if phi_c is None else [])
    phi, eps, s = _prepare(phi, eps, sigma, len(free), "overlap", "phi")
    _check_phi_c(phi, phi_c)
    w = _weights(eps, s)
    if phi_c is None:
        (slope, intercept), _ = _weighted_lstsq(
            np.column_stack((phi, np.ones_like(phi))), eps, w, False
        )
        pc = -intercept / slope if slope != 0 else phi.min() - 0.1
        start = np.array([slope, pc])
    else:
        coef, _ = _weighted_lstsq((phi - phi_c)[:, None], eps, w, False)
        start = np.array([coef[0], phi_c])
    lower = np.array([-np.inf, -np.inf])
    upper = np.array([np.inf, np.inf])
    return _run("overlap", phi, eps, s, _overlap, free, start, lower, upper,
                absolute_sigma=absolute_sigma)


# --------------------------------------------------------------------------------------------
# Flow curves
# --------------------------------------------------------------------------------------------


def _fit_offset_power(
    model: str,
    x: Any,
    y: Any,
    sigma: Any,
    offset: float | None,
    x_name: str,
) -> FitResult:
    """The fit of y = offset + k x^m, the offset free (None) or held (``yield_fixed``)."""
    free = ([0] if offset is None else []) + [1, 2]
    x, y, s = _prepare(x, y, sigma, len(free), model, x_name)
    nonpositive = x[x <= 0]
    if nonpositive.size:
        raise ValueError(f"{x_name}={nonpositive.tolist()!r}: must be positive")
    if offset is not None:
        require_finite(offset, "yield_fixed")
    x_ref = float(np.exp(np.mean(np.log(x))))
    u = x / x_ref
    w = _weights(y, s)
    best: tuple[float, np.ndarray] | None = None
    for m in np.linspace(0.05, 1.95, 39):
        um = u**m
        if offset is None:
            coef, cost = _weighted_lstsq(np.column_stack((np.ones_like(u), um)), y, w, True)
            y0, kr = coef
        else:
            coef, cost = _weighted_lstsq(um[:, None], y - offset, w, True)
            y0, kr = offset, coef[0]
        if best is None or cost < best[0]:
            best = (cost, np.array([y0, kr, m]))
    assert best is not None
    start = best[1]
    scale = float(np.max(np.abs(y))) or 1.0
    start[1] = max(start[1], 1e-6 * scale)  # k > 0 strictly

    def internal(xx: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _offset_power(xx / x_ref, p)

    def public(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y0, kr, m = p
        factor = x_ref ** (-m)
        out = np.array([y0, kr * factor, m])
        jac = np.array([[1.0, 0.0, 0.0],
                        [0.0, factor, -kr * factor * np.log(x_ref)],
                        [0.0, 0.0, 1.0]])
        return out, jac

    lower = np.array([0.0 if offset is None else -np.inf, 0.0, 0.0])
    upper = np.array([np.inf, np.inf, 2.0])
    return _run(model, x, y, s, internal, free, start, lower, upper, public=public)


def fit_herschel_bulkley(
    rate: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None = None,
    yield_fixed: float | None = None,
    yield_fixed_err: float | None = None,
) -> FitResult:
    """Fit a Herschel-Bulkley law y = yield + k rate^m.

    Parameters
    ----------
    rate
        Shape (n,), positive: shear rates (e.g. eta_s gdot / E*).
    y
        Shape (n,): sigma, N1 or -N2 (E*).
    sigma
        Shape (n,): standard deviations of y (absolute), or None for an unweighted fit.
    yield_fixed
        Hold the yield value fixed.
    yield_fixed_err
        Standard error of the held yield value (e.g. of a quasi-static yield stress), to be
        propagated into k and m; None or 0: the held value is taken as exact. The fit is
        repeated with the yield held at ``yield_fixed +- yield_fixed_err``; with D the
        difference of the (k, m) of the two refits, the covariance becomes
        cov + (D/2)(D/2)^T (linear propagation by central differences: half the spread in
        quadrature, with the k-m correlation it induces), and the 95% intervals are
        recomputed from it with the same t quantile.

    Returns
    -------
    FitResult
        Model ``herschel_bulkley``; free parameters (yield, k, m) or (k, m). Units: yield as y,
        k as y / rate^m, m dimensionless. With ``yield_fixed_err``, ``fixed_err`` holds it.

    Raises
    ------
    TooFewPointsError
        Fewer than p + 1 points.
    FitError
        Non-positive or non-finite sigma, or an optimiser that failed.
    ValueError
        NaN or inf data, mismatched shapes, non-positive rates, a bad ``yield_fixed_err``.
    """
    if yield_fixed_err is not None and yield_fixed is None:
        raise ValueError(f"yield_fixed_err={yield_fixed_err!r}: needs yield_fixed")
    result = _fit_offset_power("herschel_bulkley", rate, y, sigma, yield_fixed, "rate")
    return _propagate_held_offset(result, "herschel_bulkley", rate, y, sigma, yield_fixed,
                                  yield_fixed_err, "rate", "yield_fixed_err")


def _propagate_held_offset(result: FitResult, model: str, x: Any, y: Any, sigma: Any,
                           held: float | None, held_err: float | None, x_name: str,
                           err_name: str) -> FitResult:
    """``result``, a fit with its offset held at ``held``, with the held value's standard
    error ``held_err`` propagated into k and m (None or 0: the held value is exact).

    The fit is repeated with the offset at ``held +- held_err``; with D the difference of the
    (k, m) of the two refits, the covariance becomes cov + (D/2)(D/2)^T (linear propagation
    by central differences), and the 95% intervals are recomputed from it with the same t
    quantile. ``fixed_err`` of the result holds ``held_err``.
    """
    if held_err is None or held_err == 0:
        return result
    if not (np.isfinite(held_err) and held_err > 0):
        raise ValueError(f"{err_name}={held_err!r}: must be finite and >= 0")
    assert held is not None
    up, down = (_fit_offset_power(model, x, y, sigma, held + sign * held_err, x_name)
                for sign in (1.0, -1.0))
    half = 0.5 * (up.params - down.params)
    cov = result.cov + np.outer(half, half)
    stderr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    width = stats.t.ppf(0.975, result.dof) * stderr
    (name,) = result.fixed
    return dataclasses.replace(
        result, cov=cov, ci95=np.column_stack((result.params - width, result.params + width)),
        fixed_err={name: float(held_err)},
    )


#: Forms of the collapse scatter of :func:`fit_master_curve`: s added in quadrature to every
#: point's error (``"absolute"``, units of y) or s times the fitted curve (``"relative"``).
SCATTER_FORMS: tuple[str, ...] = ("absolute", "relative")


def fit_master_curve(
    x: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None = None,
    yield_fixed: float | None = None,
    yield_fixed_err: float | None = None,
    scatter: str | None = None,
) -> FitResult:
    """Fit a master curve y = yield + k x^m (e.g. sigma/sigma_y = 1 + k (eta_s gdot/G)^m).

    Parameters
    ----------
    x
        Shape (n,), positive: reduced rates (eta_s gdot / G or eta_s gdot / (gamma_y^2 E*)).
    y
        Shape (n,): reduced stresses (quantity / sigma_y).
    sigma
        Shape (n,): standard deviations of y, or None.
    yield_fixed
        Hold the yield, the reduced curve's offset, fixed (1 for sigma / sigma_y); free
        (>= 0) by default.
    yield_fixed_err
        Standard error of the held yield, propagated into k and m as
        :func:`fit_herschel_bulkley` does.
    scatter
        None, or a collapse scatter added in quadrature to every point's error:
        ``"absolute"``, sqrt(sigma_i^2 + s^2) (s in units of y), or ``"relative"``,
        sqrt(sigma_i^2 + (s f(x_i))^2) with f the fitted curve (s a fraction); s is fitted so
        that chi2_red = 1 (s = 0 where the points' errors alone give chi2_red <= 1). The
        curves of different phi do not collapse to within their errors (normalisation by
        sigma_y and G, finite size), and without the term the fit follows the few most
        precise points. Alternates the fit at fixed s (and f) with the solution of
        sum r_i^2 / (sigma_i^2 + s^2 f_i^2) = n - p at fixed residuals r_i, to a relative
        1e-6 in s. Needs ``sigma``.

    Returns
    -------
    FitResult
        Model ``master_curve``; free parameters (yield, k, m) or (k, m); ``scatter`` holds s
        and ``chi2_red_errors`` the reduced chi-square with the points' own errors.

    Raises
    ------
    As :func:`fit_herschel_bulkley`; ValueError for ``scatter`` without ``sigma`` or not one
    of :data:`SCATTER_FORMS`.
    """
    if yield_fixed_err is not None and yield_fixed is None:
        raise ValueError(f"yield_fixed_err={yield_fixed_err!r}: needs yield_fixed")
    if scatter is not None and scatter not in SCATTER_FORMS:
        raise ValueError(f"scatter={scatter!r}: one of {SCATTER_FORMS} or None")
    if scatter is not None and sigma is None:
        raise ValueError(f"scatter={scatter!r}: needs sigma")
    result = _fit_offset_power("master_curve", x, y, sigma, yield_fixed, "x")
    extra = 0.0
    if scatter is not None:
        xx = np.asarray(x, dtype=float)
        yy = np.asarray(y, dtype=float)
        base = np.asarray(sigma, dtype=float)
        shape = np.ones_like(base)
        for _ in range(100):
            if scatter == "relative":
                shape = np.abs(result.predict(xx))
            residual = result.predict(xx) - yy
            new = _scatter_for_unit_chi2(residual, base, shape, result.dof)
            converged = abs(new - extra) <= 1e-6 * max(new, extra)
            extra = new
            if extra == 0.0 or converged:
                break
            result = _fit_offset_power("master_curve", x, y, np.hypot(base, extra * shape),
                                       yield_fixed, "x")
        if extra > 0.0:
            sigma = np.hypot(base, extra * shape)
        own = float(np.sum(((result.predict(xx) - yy) / base) ** 2) / result.dof)
        result = dataclasses.replace(result, scatter=extra, chi2_red_errors=own)
    return _propagate_held_offset(result, "master_curve", x, y, sigma, yield_fixed,
                                  yield_fixed_err, "x", "yield_fixed_err")


def _scatter_for_unit_chi2(residual: np.ndarray, sigma: np.ndarray, shape: np.ndarray,
                           dof: int) -> float:
    """s >= 0 with sum r_i^2 / (sigma_i^2 + s^2 shape_i^2) = dof (0 if the sum is <= dof at
    s = 0)."""
    def excess(s2: float) -> float:
        return float(np.sum(residual**2 / (sigma**2 + s2 * shape**2))) - dof

    if excess(0.0) <= 0.0:
        return 0.0
    high = float(np.sum(residual**2 / shape**2)) / dof  # excess(high) <= 0
    s2 = optimize.brentq(excess, 0.0, high, xtol=1e-14 * high, rtol=1e-12)
    return float(np.sqrt(s2))


def experimental_master_curve(x: np.ndarray) -> np.ndarray:
    """Microgel master curve sigma/sigma_y = 1 + 150 x^0.45, x = gdot eta_s / G."""
    offset, k, m = EXPERIMENTAL_MICROGEL
    return offset + k * np.asarray(x, dtype=float) ** m
