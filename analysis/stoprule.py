"""The stop rule: its settings (:class:`StopRule`) and its decision on a running series
(:func:`steady_state`).

A sheared run (forward shear or quasi-static) stops when its steady mean is known to a
relative ``precision`` over a steady window of at least ``strain_steady_min`` strain units, or
at ``strain_max`` (docs/campaign.md). The same five numbers come from a config section
(``shear``, ``quasistatic``), travel to a job as launcher options, decide there, are stored in
the run's HDF5 attributes and feed the cost model: this module is the one place that names
and checks them.

:func:`steady_state` decides, from the time series written so far, whether a run may stop:
it is *converged* when the error of the steady mean (:func:`analysis.steady.mean_errors`) is
below ``precision`` times the mean, the error is reliable (at least
:data:`analysis.steady.MIN_EFFECTIVE_SAMPLES` effective samples, the blocking plateau), the
steady window is at least ``strain_steady_min`` long, and the two halves of the window agree
(no drift, :data:`DRIFT_Z_MAX`); it *stops* when converged or when the run has reached
``strain_max``, where it keeps its honest (large) error. The window starts at
``strain_transient_min`` (where that is 0, at the first crossing of the second half's mean,
:func:`first_crossing`). The decision is a pure function of the arrays, so a resumed run
decides exactly as an uninterrupted one.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from analysis.errors import require_positive
from analysis.steady import (
    MAX_TRANSIENT_FRACTION,
    MeanError,
    as_1d,
    as_series,
    pooled_errors,
)


@dataclass(frozen=True)
class StopRule:
    """When a sheared run may stop.

    Attributes
    ----------
    precision
        Requested relative standard error of the steady mean, > 0 (e.g. 0.05).
    strain_steady_min
        Shortest accepted steady window in strain units, >= 0, at most ``strain_max``.
    strain_max
        Strain at which the run stops anyway, > 0 and finite.
    strain_window
        None: the window runs from the end of the transient; a number > 0 and below
        ``strain_max``: the last ``strain_window`` strain units.
    strain_transient_min
        The window never starts before this strain (>= 0); with ``strain_steady_min`` at most
        ``strain_max``.

    Raises
    ------
    ValueError
        At construction, naming the field and its value.
    """

    precision: float
    strain_steady_min: float
    strain_max: float
    strain_window: float | None = None
    strain_transient_min: float = 0.0

    def __post_init__(self) -> None:
        def put(name: str, value: float | None) -> None:
            object.__setattr__(self, name, value)

        put("precision", require_positive(self.precision, "precision"))
        put("strain_steady_min",
            require_positive(self.strain_steady_min, "strain_steady_min", True))
        put("strain_max", require_positive(self.strain_max, "strain_max"))
        if self.strain_steady_min > self.strain_max:
            raise ValueError(f"strain_steady_min={self.strain_steady_min!r}: must not exceed "
                             f"strain_max={self.strain_max!r}")
        if self.strain_window is not None:
            put("strain_window", require_positive(self.strain_window, "strain_window"))
            if self.strain_window >= self.strain_max:
                raise ValueError(f"strain_window={self.strain_window!r}: must be smaller than "
                                 f"strain_max={self.strain_max!r}")
        put("strain_transient_min",
            require_positive(self.strain_transient_min, "strain_transient_min", True))
        if self.strain_transient_min + self.strain_steady_min > self.strain_max:
            raise ValueError(
                f"strain_transient_min={self.strain_transient_min!r}: plus "
                f"strain_steady_min={self.strain_steady_min!r} must not exceed "
                f"strain_max={self.strain_max!r}")

    @classmethod
    def from_config(cls, section: Mapping[str, Any], name: str) -> StopRule:
        """The rule of config section ``name`` (``shear`` or ``quasistatic``); a bad value
        raises ValueError naming its config keys, e.g. ``config key 'shear.strain_max'``."""
        values = {f.name: section[f.name] for f in fields(cls) if f.name in section}
        try:
            return cls(**values)
        except ValueError as error:
            message = str(error)
            for field in fields(cls):
                message = message.replace(f"{field.name}=", f"config key '{name}.{field.name}' = ")
            raise ValueError(message) from None

    def launcher_args(self) -> list[str]:
        """The options that :meth:`from_args` reads back (``python -m analysis.jobs``)."""
        args = []
        for key, value in asdict(self).items():
            if value is not None:
                args += [f"--{key.replace('_', '-')}", repr(float(value))]
        return args

    @staticmethod
    def add_arguments(parser: argparse.ArgumentParser) -> None:
        """The options of :meth:`launcher_args` on a job's parser."""
        parser.add_argument("--precision", type=float, default=0.01,
                            help="stop when the standard error of the steady mean <= "
                            "precision |mean|")
        parser.add_argument("--strain-steady-min", type=float, default=0.0)
        parser.add_argument("--strain-max", type=float, default=1.0)
        parser.add_argument("--strain-window", type=float, default=None,
                            help="fixed steady window: the last STRAIN_WINDOW strain units")
        parser.add_argument("--strain-transient-min", type=float, default=0.0,
                            help="the steady window never starts before this strain")

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> StopRule:
        """The rule of a job's parsed options (:meth:`add_arguments`)."""
        return cls(**{f.name: getattr(args, f.name) for f in fields(cls)})

    def attrs(self) -> dict[str, float | None]:
        """The fields by name, as a run's HDF5 attribute ``stop_rule`` holds them."""
        return asdict(self)


# --------------------------------------------------------------------------------------------
# The decision on a running series
# --------------------------------------------------------------------------------------------

#: Fewest samples that :func:`steady_state` analyses (in the series and in the window).
MIN_STOP_SAMPLES = 16
#: Largest accepted |drift_z|, the difference of the two half-window means in standard errors.
DRIFT_Z_MAX = 3.0
#: Relative tolerance on ``strain_max`` (float strain counters rarely hit it exactly).
STRAIN_MAX_RTOL = 1e-9


@dataclass(frozen=True)
class SteadyState:
    """Steady state of a running sheared series and the stop decision.

    Attributes
    ----------
    strain_transient : float
        Strain of the first sample of the steady window (NaN if the series is too short).
    strain_steady : float
        Length of the steady window in strain, last minus first sample strain (NaN if too
        short).
    mean : float
        Mean of the window (units of the quantity; NaN if too short).
    sem : float
        The error of the mean, :func:`mean_error`'s ``sem`` (small-sample factor included;
        NaN if too short).
    correlation_strain : float
        g times the sample spacing, in strain: the strain between effectively independent
        samples (about twice the decay strain for an exponential correlation; NaN if too short).
    n_samples : int
        Samples in the window.
    n_eff : float
        Effectively independent samples of the window, n_samples / g (NaN if too short).
    reliable : bool
        :attr:`MeanError.reliable` of the window: n_eff >=
        :data:`analysis.steady.MIN_EFFECTIVE_SAMPLES` and
        the blocking plateau.
    drift_z : float
        (mean of the second half - mean of the first half) / sqrt(sem_1^2 + sem_2^2), each
        half's error from :func:`mean_error` (NaN if too short).
    converged : bool
        sem <= precision |mean|, ``reliable``, strain_steady >= strain_steady_min and
        |drift_z| <= :data:`DRIFT_Z_MAX`.
    stop : bool
        Converged, or the series has reached ``strain_max``.
    reason : str
        ``"precision"`` (converged), ``"strain_max"`` (not converged, at strain_max) or
        ``"running"``.
    """

    strain_transient: float
    strain_steady: float
    mean: float
    sem: float
    correlation_strain: float
    n_samples: int
    n_eff: float
    reliable: bool
    drift_z: float
    converged: bool
    stop: bool
    reason: str


def _window_error(window: dict[str, np.ndarray], plateau: bool = False) -> MeanError:
    """The error of the first series of ``window``, pooled with the others."""
    first = next(iter(window))
    return pooled_errors(window, plateau=plateau)[first]


def _drift_z(window: dict[str, np.ndarray]) -> float:
    """(mean of the second half - mean of the first) / sqrt(sem_1^2 + sem_2^2) of the first
    series of ``window``, each half's error pooled with the other series."""
    half = next(iter(window.values())).size // 2
    a = _window_error({name: x[:half] for name, x in window.items()})
    b = _window_error({name: x[half:] for name, x in window.items()})
    diff = b.mean - a.mean
    scale = float(np.hypot(a.sem, b.sem))
    if scale == 0.0:
        return 0.0 if diff == 0.0 else float(np.copysign(np.inf, diff))
    return diff / scale


def first_crossing(values: np.ndarray, max_fraction: float = MAX_TRANSIENT_FRACTION) -> int:
    """Index where the series first reaches the mean of its second half (from either side).

    A start-up never ends before it: the elastic loading of a quasi-static run from a relaxed
    packing (sigma_xy from about 0 up to sigma_y over a strain of a few sigma_y / G) or the
    relaxation of a chained run from the higher stress of the previous rate, so
    :func:`steady_state` starts its window here where no ``strain_transient_min`` is set.
    Capped at ``max_fraction`` of the series, as the transient is.
    """
    data = as_1d("values", values)
    n = data.size
    if n < 2:
        return 0
    level = float(data[n // 2 :].mean())
    side = np.sign(data[0] - level)
    if side == 0:
        return 0
    crossed = np.flatnonzero(np.sign(data - level) != side)
    first = int(crossed[0]) if crossed.size else n
    return min(first, int(max_fraction * n))


def steady_state(
    strain: np.ndarray,
    values: np.ndarray,
    rule: StopRule,
    *,
    companions: Mapping[str, np.ndarray] | None = None,
) -> SteadyState:
    """Steady mean of a running sheared series, its error, and whether the run may stop.

    The steady window (the rule's ``strain_window`` None) starts at ``strain_transient_min``,
    or, where that is 0, where the series first reaches the mean of its second half
    (:func:`first_crossing`); with ``strain_window`` it is the last ``strain_window`` strain
    units, ``strain >= strain[-1] - strain_window`` (to a relative 1e-9), never before
    ``strain_transient_min``. The start is not chosen from the data beyond that: a start
    that maximises n / g (Chodera's criterion, :func:`detect_transient`, this rule's until
    DRIVER_VERSION 2) or that moves on while the window's head differs from the rest picks
    the windows whose error is low by chance, and on the default campaign cut an overshoot
    in one seed and not in the other (``bench/error_coverage.out``). On the window of n
    samples with spacing dgamma, :func:`mean_errors` of ``values`` pooled with
    ``companions`` (the other stresses of the run, sampled alike) gives

        mean,   sem,   n_eff = n / g,   reliable,   correlation_strain = g dgamma,

    and the drift test compares the halves, drift_z = (mean_2 - mean_1) / sqrt(sem_1^2 +
    sem_2^2). The run is converged when

        sem <= precision |mean|,  reliable (n_eff >= MIN_EFFECTIVE_SAMPLES and the blocking
        plateau),  strain_steady >= strain_steady_min,  |drift_z| <= DRIFT_Z_MAX,

    and stops when converged (reason ``"precision"``) or when strain[-1] >=
    strain_max (1 - 1e-9) (reason ``"strain_max"``); otherwise it goes on (``"running"``).
    A run that reaches strain_max unconverged keeps its honest error (large where n_eff is
    small). A series or window of fewer than :data:`MIN_STOP_SAMPLES` samples is not analysed
    (NaN statistics, not converged). The result depends on the arrays only, so a resumed run
    decides as an uninterrupted one.

    Parameters
    ----------
    strain
        Shape (n,): strictly increasing, equally spaced strain of the samples (dimensionless).
    values
        Shape (n,): the quantity, e.g. sigma_xy (in E*).
    rule
        Its precision, strain_steady_min, strain_max, strain_window and strain_transient_min
        (:class:`analysis.stoprule.StopRule`, which checks them).
    companions
        Name -> shape (n,): series sampled with ``values`` whose autocorrelation is pooled
        with its own (:func:`mean_errors`; the analysis/jobs.py runs pass N1 and N2 with
        sigma_xy, as the tables average them); None: ``values`` alone.

    Returns
    -------
    SteadyState

    Raises
    ------
    ValueError
        ``strain`` not strictly increasing, or arrays not one-dimensional, of different
        shapes, or holding NaN or inf.
    """
    precision, strain_steady_min = rule.precision, rule.strain_steady_min
    strain_window, strain_transient_min = rule.strain_window, rule.strain_transient_min
    strain_max = rule.strain_max
    strain, values = as_series(strain, values)
    others: dict[str, np.ndarray] = {}
    for name, series in (companions or {}).items():
        others[str(name)] = as_series(strain, series)[1]
    steps = np.diff(strain)
    if np.any(steps <= 0.0):
        bad = int(np.flatnonzero(steps <= 0.0)[0])
        raise ValueError(
            f"strain[{bad + 1}]={float(strain[bad + 1])!r}: strain must be strictly increasing "
            f"(strain[{bad}]={float(strain[bad])!r})"
        )
    n = strain.size
    at_max = n > 0 and strain[-1] >= strain_max * (1.0 - STRAIN_MAX_RTOL)
    start = int(np.searchsorted(strain, strain_transient_min * (1 - STRAIN_MAX_RTOL)))
    if strain_window is not None:
        cut = strain[-1] - strain_window - STRAIN_MAX_RTOL * strain_window if n else 0.0
        start = max(int(np.searchsorted(strain, cut, side="left")), start)
    elif strain_transient_min == 0.0 and n >= MIN_STOP_SAMPLES:
        start = first_crossing(values)  # no minimum set: at least the rise or the relaxation
    window = values[start:]
    n_window = window.size
    if n < MIN_STOP_SAMPLES or n_window < MIN_STOP_SAMPLES:
        nan = float("nan")
        return SteadyState(
            strain_transient=float(strain[start]) if n_window else nan,
            strain_steady=float(strain[-1] - strain[start]) if n_window else nan,
            mean=float(window.mean()) if n_window else nan,
            sem=nan,
            correlation_strain=nan,
            n_samples=int(n_window),
            n_eff=nan,
            reliable=False,
            drift_z=nan,
            converged=False,
            stop=bool(at_max),
            reason="strain_max" if at_max else "running",
        )
    pooled = {"values": window} | {name: x[start:] for name, x in others.items()
                                   if name != "values"}
    error = _window_error(pooled, plateau=True)
    strain_steady = float(strain[-1] - strain[start])
    drift_z = _drift_z(pooled)
    converged = bool(
        error.sem <= precision * abs(error.mean)
        and error.reliable
        and strain_steady >= strain_steady_min
        and abs(drift_z) <= DRIFT_Z_MAX
    )
    if converged:
        reason = "precision"
    elif at_max:
        reason = "strain_max"
    else:
        reason = "running"
    return SteadyState(
        strain_transient=float(strain[start]),
        strain_steady=strain_steady,
        mean=error.mean,
        sem=error.sem,
        correlation_strain=error.g * strain_steady / (n_window - 1),
        n_samples=int(n_window),
        n_eff=error.n_eff,
        reliable=error.reliable,
        drift_z=drift_z,
        converged=converged,
        stop=bool(converged or at_max),
        reason=reason,
    )
