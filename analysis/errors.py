"""Exceptions raised by the analysis package.

Every exception carries the offending value(s) as attributes, so that a caller (a workflow
script, a table builder) can record why something failed instead of parsing a message. All
derive from :class:`AnalysisError`; the ones about bad input values also derive from
:class:`ValueError` so that generic ``except ValueError`` handlers keep working.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class AnalysisError(Exception):
    """Base class of every error raised by :mod:`analysis`."""


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


class FileFormatError(AnalysisError, ValueError):
    """A file does not have the expected format.

    Attributes
    ----------
    path : pathlib.Path
        The file.
    line : int or None
        1-based line number of the problem, if it is tied to a line.
    reason : str
        What is wrong.
    """

    def __init__(self, path: str | Path, reason: str, line: int | None = None) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}" if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {reason}")


class MissingUnitsError(AnalysisError, ValueError):
    """A time-series column has no known unit.

    Attributes
    ----------
    column : str
        The column without a unit.
    """

    def __init__(self, column: str) -> None:
        self.column = column
        super().__init__(
            f"no unit known for column {column!r}; pass it in the 'units' mapping"
        )


class MissingColumnsError(AnalysisError, KeyError):
    """A table lacks required columns.

    Attributes
    ----------
    missing : tuple of str
        The missing column names.
    """

    def __init__(self, missing: Sequence[str], what: str = "table") -> None:
        self.missing = tuple(missing)
        self.what = what
        super().__init__(f"{what} lacks column(s) {list(self.missing)}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


# --------------------------------------------------------------------------------------------
# Input arrays
# --------------------------------------------------------------------------------------------


class ShapeMismatchError(AnalysisError, ValueError):
    """Arrays that must have matching or specific shapes do not.

    Attributes
    ----------
    shapes : dict
        Name -> shape of the arrays involved.
    """

    def __init__(self, shapes: dict[str, tuple[int, ...]], expected: str) -> None:
        self.shapes = dict(shapes)
        self.expected = expected
        super().__init__(f"shapes {self.shapes} do not satisfy: {expected}")


class NonFiniteDataError(AnalysisError, ValueError):
    """Input data contain NaN or infinite values.

    Attributes
    ----------
    name : str
        Name of the array.
    indices : tuple of int
        Positions of the non-finite entries (flattened).
    """

    def __init__(self, name: str, indices: Sequence[int]) -> None:
        self.name = name
        self.indices = tuple(int(i) for i in indices)
        shown = list(self.indices[:10])
        more = "" if len(self.indices) <= 10 else f" and {len(self.indices) - 10} more"
        super().__init__(f"{name} has non-finite values at indices {shown}{more}")


class InvalidValueError(AnalysisError, ValueError):
    """A scalar or array argument is outside its allowed range.

    Attributes
    ----------
    name : str
        Name of the argument.
    value : object
        The offending value.
    """

    def __init__(self, name: str, value: object, requirement: str) -> None:
        self.name = name
        self.value = value
        self.requirement = requirement
        super().__init__(f"{name}={value!r}: {requirement}")


class WindowTooShortError(AnalysisError, ValueError):
    """The steady-state averaging window holds too few samples.

    Attributes
    ----------
    n_samples : int
        Samples with strain >= strain_min.
    n_required : int
        The minimum required.
    strain_min : float
        Start of the window.
    strain_max : float
        Largest strain in the series (NaN for an empty series).
    """

    def __init__(
        self, n_samples: int, n_required: int, strain_min: float, strain_max: float
    ) -> None:
        self.n_samples = n_samples
        self.n_required = n_required
        self.strain_min = strain_min
        self.strain_max = strain_max
        super().__init__(
            f"steady window strain >= {strain_min} holds {n_samples} samples "
            f"(need {n_required}); the series ends at strain {strain_max}"
        )


class UnknownParticleError(AnalysisError, ValueError):
    """A contact names a particle id that is not in the particle list.

    Attributes
    ----------
    ids : tuple of int
        The unknown ids.
    """

    def __init__(self, ids: Sequence[int]) -> None:
        self.ids = tuple(int(i) for i in ids)
        super().__init__(f"contacts reference unknown particle ids {list(self.ids[:10])}")


class UnknownLawError(AnalysisError, ValueError):
    """A force-law label is not one of ``powerN`` or ``piecewise``.

    Attributes
    ----------
    law : str
        The label.
    """

    def __init__(self, law: str) -> None:
        self.law = law
        super().__init__(f"unknown force law {law!r}: expected 'power<n>' or 'piecewise'")


# --------------------------------------------------------------------------------------------
# Fits
# --------------------------------------------------------------------------------------------


class FitError(AnalysisError, ValueError):
    """Base class of the errors raised by :mod:`analysis.fits`."""


class TooFewPointsError(FitError):
    """Fewer data points than needed for the free parameters (need ``n_params + 1``).

    Attributes
    ----------
    n_points : int
        Usable points.
    n_params : int
        Free parameters of the model.
    """

    def __init__(self, n_points: int, n_params: int, model: str = "") -> None:
        self.n_points = n_points
        self.n_params = n_params
        self.model = model
        super().__init__(
            f"{model or 'fit'}: {n_points} points for {n_params} free parameters "
            f"(need at least {n_params + 1})"
        )


class BelowCriticalError(FitError):
    """Volume fractions at or below the (fixed) critical volume fraction phi_c.

    Attributes
    ----------
    phi_c : float
        The critical volume fraction.
    phi : tuple of float
        The offending volume fractions.
    """

    def __init__(self, phi_c: float, phi: Sequence[float]) -> None:
        self.phi_c = float(phi_c)
        self.phi = tuple(float(p) for p in phi)
        super().__init__(
            f"volume fractions {list(self.phi)} are not above phi_c = {self.phi_c}"
        )


class InvalidSigmaError(FitError):
    """Standard deviations passed to a fit are not all positive and finite.

    Attributes
    ----------
    indices : tuple of int
        Positions of the bad entries.
    values : tuple of float
        The bad entries.
    """

    def __init__(self, indices: Sequence[int], values: Sequence[float]) -> None:
        self.indices = tuple(int(i) for i in indices)
        self.values = tuple(float(v) for v in values)
        super().__init__(
            f"sigma must be positive and finite; bad entries {list(self.values[:10])} "
            f"at {list(self.indices[:10])}"
        )


class FitDidNotConvergeError(FitError):
    """The least-squares optimiser stopped without converging.

    Attributes
    ----------
    model : str
        The model being fitted.
    message : str
        The optimiser's message.
    """

    def __init__(self, model: str, message: str) -> None:
        self.model = model
        self.message = message
        super().__init__(f"{model}: least squares did not converge: {message}")
