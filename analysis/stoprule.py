"""The stop rule's settings: one frozen :class:`StopRule`, validated where it is made.

A sheared run (forward shear or quasi-static) stops when its steady mean is known to a
relative ``precision`` over a steady window of at least ``strain_steady_min`` strain units, or
at ``strain_max`` (:func:`analysis.steady.steady_state` decides, docs/campaign.md). The same
five numbers come from a config section (``shear``, ``quasistatic``), travel to a job as
launcher options, decide there, are stored in the run's HDF5 attributes and feed the cost
model: this module is the one place that names and checks them. It imports nothing heavy, so
that the Snakefile and every job may use it.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any


def _positive(name: str, value: Any, allow_zero: bool = False) -> float:
    value = float(value)
    ok = math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name}={value!r}: must be finite and {bound}")
    return value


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

        put("precision", _positive("precision", self.precision))
        put("strain_steady_min", _positive("strain_steady_min", self.strain_steady_min, True))
        put("strain_max", _positive("strain_max", self.strain_max))
        if self.strain_steady_min > self.strain_max:
            raise ValueError(f"strain_steady_min={self.strain_steady_min!r}: must not exceed "
                             f"strain_max={self.strain_max!r}")
        if self.strain_window is not None:
            put("strain_window", _positive("strain_window", self.strain_window))
            if self.strain_window >= self.strain_max:
                raise ValueError(f"strain_window={self.strain_window!r}: must be smaller than "
                                 f"strain_max={self.strain_max!r}")
        put("strain_transient_min",
            _positive("strain_transient_min", self.strain_transient_min, True))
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
