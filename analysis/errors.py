"""Exceptions of the analysis package, and its value checks :func:`require_finite` and
:func:`require_positive`.

Bad arguments raise plain :class:`ValueError` (:class:`KeyError` for a missing column), with a
message that names the argument and the bad value. The classes here are :class:`FitError` and
its subclass :class:`TooFewPointsError`, which callers catch (a failed fit is recorded, not
fatal), and :class:`FileFormatError`, which names the file and line. All are ValueErrors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike


class FileFormatError(ValueError):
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


class FitError(ValueError):
    """A fit could not be made (e.g. phi at or below a fixed phi_c, a non-positive sigma, an
    optimiser that did not converge); the table builders catch it and record the reason."""


class TooFewPointsError(FitError):
    """Fewer data points than needed for the free parameters (need ``n_params + 1``).

    Attributes
    ----------
    n_points : int
        Usable points.
    n_params : int
        Free parameters of the model.
    model : str
        The model (or function) that needed them.
    """

    def __init__(self, n_points: int, n_params: int, model: str = "") -> None:
        self.n_points = n_points
        self.n_params = n_params
        self.model = model
        super().__init__(
            f"{model or 'fit'}: {n_points} points for {n_params} free parameters "
            f"(need at least {n_params + 1})"
        )


def require_finite(values: ArrayLike, what: str) -> None:
    """Raise :class:`ValueError` unless every value is finite (no NaN, no inf).

    Parameters
    ----------
    values
        A scalar or an array of any shape.
    what
        Name of the values in the message, e.g. ``"strain"``.

    Raises
    ------
    ValueError
        For a scalar, ``"<what>=<value>: must be finite"``; for an array, ``"<what> has N
        non-finite value(s) at indices [...]"`` (flattened indices, the first ten shown).
    """
    array = np.asarray(values, dtype=float)
    bad = np.flatnonzero(~np.isfinite(array))
    if not bad.size:
        return
    if array.ndim == 0:
        raise ValueError(f"{what}={array.item()!r}: must be finite")
    more = "" if bad.size <= 10 else f" and {bad.size - 10} more"
    raise ValueError(
        f"{what} has {bad.size} non-finite value(s) at indices {bad[:10].tolist()}{more}"
    )


def require_positive(value: float, what: str, allow_zero: bool = False) -> float:
    """``value`` as a float; :class:`ValueError` (``"<what>=<value>: must be finite and > 0"``,
    or ``>= 0`` with ``allow_zero``) unless it is finite and above (or at) zero."""
    value = float(value)
    if not (np.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{what}={value!r}: must be finite and {bound}")
    return value
