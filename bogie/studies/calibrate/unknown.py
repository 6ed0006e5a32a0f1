"""A parameter a calibration fits (:class:`Unknown`): its bounds and its scaled value ``u`` in
[0, 1], logarithmic or linear."""

from __future__ import annotations

import math
from dataclasses import dataclass

from bogie.errors import InputError
from bogie.model.params import PARAMETER_NAMES
from bogie.studies.motion_targets import is_number


@dataclass(frozen=True)
class Unknown:
    """A parameter to find, between ``low`` and ``high`` (its units: BogieParams.units()).

    ``scale``: "log", "linear" or "auto" (log where ``low > 0`` and ``high >= 10 * low``)."""

    name: str
    low: float
    high: float
    scale: str = "auto"

    def __post_init__(self) -> None:
        if self.name not in PARAMETER_NAMES or self.name == "spin_preload":
            raise InputError(
                f"unknown parameter {self.name!r}; known: "
                f"{', '.join(n for n in PARAMETER_NAMES if n != 'spin_preload')}"
            )
        if not (is_number(self.low) and is_number(self.high) and self.low < self.high):
            raise InputError(
                f"the bounds of {self.name} must be finite with low < high; got "
                f"[{self.low}, {self.high}]"
            )
        if self.scale not in ("auto", "log", "linear"):
            raise InputError(f"the scale of {self.name} is auto, log or linear; got {self.scale!r}")
        if self.scale == "log" and self.low <= 0:
            raise InputError(f"a log-scaled {self.name} needs low > 0; got {self.low}")

    @property
    def log(self) -> bool:
        return self.scale == "log" or (
            self.scale == "auto" and self.low > 0 and self.high >= 10 * self.low
        )

    def to_u(self, x: float) -> float:
        """The scaled value in [0, 1] of the parameter value ``x``."""
        if self.log:
            return math.log(x / self.low) / math.log(self.high / self.low)
        return (x - self.low) / (self.high - self.low)

    def from_u(self, u: float) -> float:
        if self.log:
            return float(self.low * (self.high / self.low) ** u)
        return float(self.low + u * (self.high - self.low))

    def d_u(self, x: float) -> float:
        """d u / d ln(x) (d u / d(x / span) where x = 0)."""
        if self.log:
            return 1.0 / math.log(self.high / self.low)
        return (abs(x) if x else self.high - self.low) / (self.high - self.low)
