"""What a calibration target can fix: the quantities (:data:`QUANTITIES`, their units and
meanings, the points of a branch each costs), the margins of the one-sided ones, the target
(:class:`Target`) and the error of a quantity the model lacks (:class:`UnreachableError`)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any

from bogie.dynamics.events import NEIMARK_SACKER, PERIOD_DOUBLING, SYMMETRY_BREAKING
from bogie.errors import ConvergenceError, InputError
from bogie.studies.motion_targets import (
    ATTRACTOR,
    CLASSES,
    HYSTERESIS_END,
    IRREGULAR_END,
    LYAPUNOV,
    MOTION_QUANTITIES,
    PATH_ENDS,
    AttractorClass,
    Protocol,
    is_number,
    side_name,
)
from bogie.studies.motion_targets import protocol as motion_protocol


@dataclass(frozen=True)
class Quantity:
    """A bifurcation value a target can fix."""

    unit: str
    meaning: str
    # How many points of the branch from the Hopf point one evaluation follows to compute
    # it, about (the cost model): none, to the fold C, on to the end of the stable cycles D.
    branch_points: int = 0


SYMMETRY_MARGIN = "symmetry_margin"
ASYMMETRIC_END = "asymmetric_end_speed"
ASYMMETRIC_WINDOW = "asymmetric_window"
TO_FOLD, TO_END = 60, 200  # measured: 45 and 150-200 (bench/bench_cost.py)
# Points on the asymmetric branch born at D (gao2012: 55 to its Neimark-Sacker point 13 m/s
# above D).
TO_ASYMMETRIC_END = 60
QUANTITIES: dict[str, Quantity] = {
    "hopf_speed": Quantity(
        "m/s", "the linear critical speed V_A, the Hopf point of the stationary solution"
    ),
    "hopf_frequency": Quantity("Hz", "the frequency of the oscillation born at V_A"),
    "hopf_type": Quantity(
        "-", "subcritical (the cycles born at V_A are unstable and exist below it) or supercritical"
    ),
    "fold_speed": Quantity("m/s", "the nonlinear critical speed V_C, the fold of cycles", TO_FOLD),
    "fold_period": Quantity("s", "the period of the cycle at V_C", TO_FOLD),
    "fold_amplitude": Quantity("m", "max |yw1| on the cycle at V_C", TO_FOLD),
    "grazing_speed": Quantity(
        "m/s",
        "V_G, where the cycles born at V_A first touch a flange: the first grazing on the "
        "branch from the Hopf point (on gao2012 a few mm/s beside C)",
        TO_FOLD,
    ),
    "grazing_period": Quantity("s", "the period of the cycle at V_G", TO_FOLD),
    "grazing_amplitude": Quantity("m", "max |yw1| on the cycle at V_G", TO_FOLD),
    "branch_point_speed": Quantity(
        "m/s",
        "V_D, where the stable symmetric cycles end (the "
        "paper's D, a symmetry-breaking point; or a period "
        "doubling or Neimark-Sacker point)",
        TO_END,
    ),
    "branch_point_period": Quantity("s", "the period of the cycle at V_D", TO_END),
    "branch_point_amplitude": Quantity("m", "max |yw1| on the cycle at V_D", TO_END),
    "branch_point_kind": Quantity(
        "-",
        "how the stable symmetric cycles end at V_D: "
        "symmetry_breaking (the paper's D), period_doubling or "
        "neimark_sacker",
        TO_END,
    ),
    "branch_point_curvature": Quantity(
        "1/mm^2",
        "the normal-form coefficient of the "
        "pitchfork D: (V - V_D) / V_D over a^2 on the "
        "asymmetric cycles born there, a their asymmetry [mm] "
        "(the mean state's distance from its mirror image); "
        "> 0: they lie above D, < 0: below it (the motion "
        "jumps at D, with hysteresis)",
        TO_END,
    ),
    "branch_point_criticality": Quantity(
        "-",
        "subcritical or supercritical: the sign of branch_point_curvature, with a margin",
        TO_END,
    ),
    ASYMMETRIC_END: Quantity(
        "m/s",
        "V_E, where the stable asymmetric cycles born at a symmetry-breaking D lose their "
        "stability (a period doubling, a Neimark-Sacker point or a fold on the branch born "
        "there); V_D itself where D is subcritical (those cycles are born unstable, below "
        "it): the upper end of the asymmetric periodic window above D",
        TO_END + TO_ASYMMETRIC_END,
    ),
    ASYMMETRIC_WINDOW: Quantity(
        "m/s",
        "V_E - V_D, the width of the asymmetric periodic window above D (0 where D is "
        "subcritical): the paper's motion leaves D at once, into chaos; a one-sided target: "
        "at most its value",
        TO_END + TO_ASYMMETRIC_END,
    ),
    SYMMETRY_MARGIN: Quantity(
        "-",
        "how far the stable symmetric cycles from C to D stay from "
        "breaking their symmetry below D: 1 + their most negative real "
        "half-period multiplier, up to 1 % below V_D (0: they break it "
        "there; a one-sided target: at least its value)",
        TO_END,
    ),
    "base_frequency": Quantity(
        "Hz",
        "1 / period of the symmetric cycle at a given speed, on the branch from C (stable up to D)",
        TO_END,
    ),
    ATTRACTOR: Quantity(
        "-",
        "the motion a path reaches at a speed (from protocol.start, up "
        "or down): " + ", ".join(CLASSES) + "; periodic ones may add their "
        "number of Sigma1 points",
    ),
    HYSTERESIS_END: Quantity(
        "m/s",
        "where a down path started at a speed above D turns symmetric again, located by bisection",
    ),
    IRREGULAR_END: Quantity(
        "m/s",
        "where a down path started at a speed in irregular motion turns regular again "
        "(stationary or periodic), located by bisection: the lower end of a chaotic attractor",
    ),
    LYAPUNOV: Quantity(
        "1/s",
        "a Lyapunov exponent at a speed (protocol.exponent, 1: the "
        "largest), the mean over two or more initial states, their spread "
        "its tolerance",
    ),
}
HOPF_TYPES = ("subcritical", "supercritical")
# The hopf_type constraint holds when the cycle of 0.1 mm lies this far (relative to V_A) on
# the asked side of V_A: about 1 mm/s, far above the error of its correction.
TYPE_MARGIN = 1e-5
# The branch_point_kind constraint holds when the asked kind ends the stable symmetric
# cycles this far (relative to V_D) ahead of any other kind: about 0.1 m/s.
KIND_MARGIN = 1e-3
# The branch_point_criticality constraint holds when the curvature has the asked sign by this
# much [1/mm^2]: the asymmetric cycles of 1 mm of asymmetry lie 1.25 cm/s from V_D = 125 m/s
# (gao2012's: 0.3, supercritical).
CRITICALITY_MARGIN = 0.01
STABLE_SYMMETRIC_ENDS = (SYMMETRY_BREAKING, PERIOD_DOUBLING, NEIMARK_SACKER)
_CONSTRAINTS = ("hopf_type", "branch_point_kind", "branch_point_criticality")
# The quantities measured at a speed (``Target.speed``).
_AT_SPEED = ("base_frequency", *MOTION_QUANTITIES)


@dataclass(frozen=True)
class Target:
    """A value the model must reproduce: a number in the quantity's unit, or for
    ``hopf_type`` "subcritical" or "supercritical", for ``branch_point_kind`` a kind, for
    ``attractor`` a class (:mod:`bogie.studies.motion_targets`). ``speed`` [m/s]: where
    ``base_frequency``, ``attractor`` and ``lyapunov`` are measured, where the down path of
    ``hysteresis_end`` and ``irregular_end`` starts (those quantities only). ``protocol``: how
    a motion target is computed (:func:`bogie.studies.motion_targets.protocol`; those
    quantities only)."""

    quantity: str
    value: float | str
    weight: float = 1.0
    speed: float | None = None
    protocol: Mapping[str, Any] | None = field(default=None, hash=False)

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITIES:
            raise InputError(f"unknown quantity {self.quantity!r}; known: {', '.join(QUANTITIES)}")
        if self.quantity in _CONSTRAINTS:
            allowed = {
                "hopf_type": HOPF_TYPES,
                "branch_point_kind": STABLE_SYMMETRIC_ENDS,
                "branch_point_criticality": HOPF_TYPES,
            }[self.quantity]
            if self.value not in allowed:
                raise InputError(
                    f"the target {self.quantity} is one of {allowed}; got {self.value!r}"
                )
        elif self.quantity == ATTRACTOR:
            AttractorClass.parse(self.value)
        elif self.quantity == LYAPUNOV:
            if not is_number(self.value):
                raise InputError(
                    f"the target lyapunov must be a finite number [1/s]; got {self.value!r}"
                )
        elif not (is_number(self.value) and float(self.value) > 0):
            raise InputError(f"the target {self.quantity} must be finite and > 0; got {self.value}")
        if not (is_number(self.weight) and self.weight > 0):
            raise InputError(
                f"the weight of {self.quantity} must be finite and > 0; got {self.weight}"
            )
        if self.speed is None and self.quantity in _AT_SPEED:
            where = "its down path starts" if self.quantity in PATH_ENDS else "it is measured"
            raise InputError(f"{self.quantity} needs the speed where {where}")
        if self.speed is not None and self.quantity not in _AT_SPEED:
            raise InputError(
                f"{self.quantity} takes no speed (only {', '.join(_AT_SPEED)} do); "
                f"got {self.quantity} at speed {self.speed}"
            )
        if self.speed is not None and not (is_number(self.speed) and self.speed > 0):
            raise InputError(f"the speed of {self.quantity} must be > 0 m/s; got {self.speed}")
        if self.quantity in MOTION_QUANTITIES:
            if self.protocol is not None and not isinstance(self.protocol, Mapping):
                raise InputError(
                    f"the protocol of {self.quantity} is a JSON object; got {self.protocol!r}"
                )
            self.motion  # noqa: B018  (read, and so checked, at construction)
        elif self.protocol is not None:
            raise InputError(
                f"only {', '.join(MOTION_QUANTITIES)} take a protocol; got one for {self.quantity}"
            )

    @cached_property
    def motion(self) -> Protocol:
        """The protocol of a motion target (:class:`bogie.studies.motion_targets.Protocol`),
        read once (its key and its grouping read it at every evaluation)."""
        return motion_protocol(self.quantity, self.protocol)

    @property
    def key(self) -> str:
        """The target's name in results: the quantity, ``@speed`` for those at a speed; an
        attractor's the side of its path (``attractor@125.5_up``), a Lyapunov exponent's its
        number (``lyapunov1@125.5``)."""
        if self.speed is None:
            return self.quantity
        if self.quantity == ATTRACTOR:
            start = self.motion.start
            assert start is not None
            return f"{self.quantity}@{self.speed:g}_{side_name(self.speed, start)}"
        if self.quantity == LYAPUNOV:
            return f"{self.quantity}{self.motion.exponent}@{self.speed:g}"
        return f"{self.quantity}@{self.speed:g}"

    def as_dict(self) -> dict[str, Any]:
        """The request's form (``protocol`` only where given)."""
        data = asdict(self)
        if self.protocol is None:
            del data["protocol"]
        else:
            data["protocol"] = json.loads(json.dumps(self.protocol))
        return data


class UnreachableError(ConvergenceError):
    """The model with these parameters has no such bifurcation value (in the speed range)."""

    def __init__(self, quantity: str, reason: str) -> None:
        super().__init__(f"{quantity}: {reason}")
        self.quantity, self.reason = quantity, reason

    def __reduce__(self) -> tuple[Any, ...]:  # to cross process boundaries
        return type(self), (self.quantity, self.reason)
