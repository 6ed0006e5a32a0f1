"""Calibration: the values of unknown parameters for which the model's bifurcation values match
given ones (published for a vehicle, or measured on one), as bounded least squares.

A target fixes one of the :data:`QUANTITIES` (the paper's letters: A the Hopf point of the
stationary solution, C the fold of cycles, the nonlinear critical speed, D the end of the
stable symmetric cycles) with a weight; ``base_frequency`` also takes the speed where it is
measured. The residual of a target is ``weight * (computed - value) / value``, except for
``hopf_type`` and ``branch_point_kind``: one-sided constraints, zero when the cycles born at A
have the asked direction (see :class:`bogie.studies.stationary.HopfType`), or the stable
symmetric cycles end at D by the asked bifurcation, with a margin; ``weight`` times the miss in
units of the margin otherwise. A ``prior`` adds ``prior * (u - u_base)`` per unknown (``u``
its scaled value, below), a pull toward the base values that also makes a fit with more
unknowns than targets well posed.

Unknowns vary between bounds, scaled to ``u`` in [0, 1]: logarithmically where they span a
decade or more, linearly otherwise (:class:`Unknown`). The optimiser is scipy's trust-region
reflective least squares (:mod:`bogie.dynamics.fitting`); the Jacobian's columns are evaluated
in parallel on the executor, every evaluation is yielded (and can be stored: a calibration
resumes from its stored evaluations), and the result (:class:`Calibration`) says, per target,
the computed value and relative error; per unknown, the fitted value and whether it sits on a
bound; the sensitivities ``d ln(quantity) / d ln(parameter)`` at the answer, their singular
values, and the parameter combinations the targets do not identify.

A calibration is asked by :class:`CalibrationOptions`, the JSON object of ``bogie calibrate
--spec`` and the body of the service's calibration job (there with ``"kind":
"calibration"``)::

    {"params": {"preset": "reference", "overrides": {"spin_preload": false}},
     "unknowns": [{"name": "lt", "low": 1.0, "high": 1.5}],
     "targets": [{"quantity": "fold_speed", "value": 74.811, "weight": 200}],
     "prior": 0.0, "v_min": 40.0, "v_max": 140.0, "max_evaluations": 200,
     "tolerance": 1e-10}
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Annotated, Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, ValidationInfo, field_validator, model_validator

from bogie.dynamics.branching import pitchfork_curvature, switch_at
from bogie.dynamics.events import NEIMARK_SACKER, PERIOD_DOUBLING, SYMMETRY_BREAKING
from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.dynamics.fitting import (
    FitResult,
    SearchResult,
    Trial,
    global_search,
    least_squares_fit,
)
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import Start, follow_branch, start_from_guess
from bogie.errors import BogieError, ConvergenceError, InputError, ParameterError
from bogie.model.params import PARAMETER_NAMES, BogieParams
from bogie.model.system import BOGIE
from bogie.studies.branches import is_critical_fold, max_abs_yw1
from bogie.studies.continuation import (
    STATE_SCALE,
    ContinuationOptions,
    branch_settings,
    start_from_hopf,
)
from bogie.studies.motion_targets import (
    ATTRACTOR,
    CLASSES,
    HYSTERESIS_END,
    IRREGULAR_END,
    LYAPUNOV,
    LYAPUNOV_FLOOR,
    MOTION_QUANTITIES,
    PATH_ENDS,
    PROTOCOL_KEYS,
    AttractorClass,
    Protocol,
    attractor_classes,
    group,
    is_number,
    lyapunov_exponents,
    mean_and_spread,
    path_end,
    path_key,
    side_name,
    spectrum_key,
)
from bogie.studies.motion_targets import protocol as motion_protocol
from bogie.studies.options import (
    Flags,
    Speed,
    Strict,
    StudyOptions,
    above_v_min,
    core_rule,
)
from bogie.studies.simulate import SECTIONS
from bogie.studies.stationary import StationaryOptions, hopf_point, hopf_type

FORMAT = "bogie.calibration"
FORMAT_VERSION = 2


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
# An unknown within this (of its scaled range) of a bound sits on it: the trust-region
# reflective method keeps its iterates strictly inside.
AT_BOUND = 1e-6
# The branch_point_kind constraint holds when the asked kind ends the stable symmetric
# cycles this far (relative to V_D) ahead of any other kind: about 0.1 m/s.
KIND_MARGIN = 1e-3
# Singular values below this fraction of the largest mark combinations not identified.
IDENTIFIED = 1e-3

_FOLD = ("fold_speed", "fold_period", "fold_amplitude")
_BRANCH_POINT = ("branch_point_speed", "branch_point_period", "branch_point_amplitude")
_ENDS = (SYMMETRY_BREAKING, PERIOD_DOUBLING, NEIMARK_SACKER)
_CONSTRAINTS = ("hopf_type", "branch_point_kind", "branch_point_criticality")
_CURVATURE = {"branch_point_curvature", "branch_point_criticality"}
# Beyond D, on the asymmetric cycles born there.
_BEYOND_D = {*_CURVATURE, ASYMMETRIC_END}
# The most points followed on that branch in search of V_E (the branch may also leave the
# speed range first).
ASYMMETRIC_POINTS = 300
# The symmetry_margin is read on the stable symmetric cycles up to this fraction below V_D
# (their half-period multiplier goes to -1 at D itself).
MARGIN_GAP = 0.01
# The branch_point_criticality constraint holds when the curvature has the asked sign by this
# much [1/mm^2]: the asymmetric cycles of 1 mm of asymmetry lie 1.25 cm/s from V_D = 125 m/s
# (gao2012's: 0.3, supercritical).
CRITICALITY_MARGIN = 0.01
# The points of the asymmetric branch the curvature is fitted over (see pitchfork_curvature).
CURVATURE_POINTS = 4
# A motion target a search did not compute (its candidate too far from the other targets)
# counts this times its weight: more than any computed attractor target's miss (at most 1).
SKIPPED_RESIDUAL = 2.0
# Each residual of a start the model cannot be evaluated at (allowed where a search comes
# first): far above any computed one, so that every evaluated candidate ranks before it.
UNREACHED_RESIDUAL = 1e3
# Targets whose residual is no relative error (no sensitivity d ln q / d ln p is read of them).
_NOT_RELATIVE = (*_CONSTRAINTS, SYMMETRY_MARGIN, ATTRACTOR, LYAPUNOV)
# The quantities measured at a speed (``Target.speed``).
_AT_SPEED = ("base_frequency", *MOTION_QUANTITIES)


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
                "branch_point_kind": _ENDS,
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


QuantityName = Literal[tuple(QUANTITIES)]  # type: ignore[valid-type]


def parse_unknown(text: str) -> dict[str, Any]:
    """``name=low:high[:scale]`` as a calibration unknown (the request's form)."""
    name, _, bounds = text.partition("=")
    parts = bounds.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        entry: dict[str, Any] = {
            "name": name.strip(),
            "low": float(parts[0]),
            "high": float(parts[1]),
        }
    except ValueError:
        raise InputError(
            f"an unknown is name=low:high[:log|linear], e.g. kpy=1e6:1e7; got {text!r}"
        ) from None
    if len(parts) == 3:
        entry["scale"] = parts[2].strip()
    return entry


def parse_target(text: str) -> dict[str, Any]:
    """``quantity[@speed]=value[:weight]`` as a calibration target (the request's form)."""
    quantity, _, rest = text.partition("=")
    quantity, _, speed = quantity.strip().partition("@")
    value, _, weight = rest.partition(":")
    entry: dict[str, Any] = {"quantity": quantity}
    try:
        named = QUANTITIES.get(quantity) is not None and QUANTITIES[quantity].unit == "-"
        entry["value"] = value.strip() if named else float(value)
        if weight:
            entry["weight"] = float(weight)
        if speed:
            entry["speed"] = float(speed)
    except ValueError:
        raise InputError(
            "a target is quantity[@speed]=value[:weight], e.g. fold_speed=74.8, "
            f"base_frequency@125=3.896:100 or hopf_type=subcritical; got {text!r}"
        ) from None
    return entry


class UnknownSpec(Strict):
    """A parameter to fit, within bounds (units of docs/model.md); ``scale``: log, linear or auto
    (log where the bounds span a decade). Checked by the core (bogie.studies.calibrate)."""

    name: str
    low: float
    high: float
    scale: Literal["auto", "log", "linear"] = "auto"

    @model_validator(mode="after")
    def _core_rules(self) -> UnknownSpec:
        self.build()
        return self

    def build(self) -> Unknown:
        """The core's unknown (its rules an error of this model)."""
        return core_rule(Unknown, **self.model_dump())


class TargetSpec(Strict):
    """A bifurcation value or a property of the motion to reproduce
    (bogie.studies.calibrate.QUANTITIES; hopf_type, branch_point_kind and attractor take a
    name), its weight; for base_frequency, attractor and lyapunov the speed where it is
    measured, for hysteresis_end and irregular_end the speed its down path starts at [m/s];
    for the motion
    quantities how they are computed (protocol: bogie.studies.motion_targets)."""

    quantity: QuantityName  # type: ignore[valid-type]
    value: float | str
    weight: float = Field(1.0, gt=0, le=1e9)
    speed: Speed | None = None
    protocol: dict[str, Any] | None = Field(
        None,
        description="; ".join(f"{q}: {', '.join(keys)}" for q, keys in PROTOCOL_KEYS.items())
        + " (start: the path's first speed [m/s]; starts: two or more initial states)",
    )

    @model_validator(mode="after")
    def _core_rules(self) -> TargetSpec:
        self.build()
        return self

    def build(self) -> Target:
        """The core's target (its rules an error of this model)."""
        return core_rule(Target, **self.model_dump(exclude_none=True))


class SearchSpec(Strict):
    """A global stage (bogie.dynamics.fitting.global_search): differential evolution over the
    scaled unknowns, the least squares then from its best candidate."""

    population: int = Field(40, ge=5, le=10_000, description="candidates a generation")
    generations: int = Field(10, ge=0, le=1_000, description="generations after the first")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="the random seed (a rerun: the same)")
    stage: float | None = Field(
        None,
        gt=0,
        description="compute the motion targets only where the other targets cost at most this",
    )

    @property
    def evaluations(self) -> int:
        return self.population * (self.generations + 1)


class CalibrationOptions(StudyOptions):
    """Fit unknown parameters, within bounds, so that the model reproduces given bifurcation
    values in the weighted least-squares sense (scipy's trust-region reflective method; the
    Jacobian's columns in parallel on the workers)."""

    unknowns: Annotated[
        list[UnknownSpec],
        Flags(
            aliases=("--unknown",),
            parse=parse_unknown,
            repeat=True,
            metavar="NAME=LOW:HIGH[:SCALE]",
        ),
    ] = Field(
        min_length=1,
        max_length=40,
        description="parameters to fit, their bounds and scale "
        "(log, linear; default: log where the bounds span a decade); repeat for several",
        json_schema_extra={"example": [{"name": "kpy", "low": 1e6, "high": 1e7}]},
    )
    targets: Annotated[
        list[TargetSpec],
        Flags(
            aliases=("--target",),
            parse=parse_target,
            repeat=True,
            metavar="QUANTITY[@SPEED]=VALUE[:WEIGHT]",
        ),
    ] = Field(
        min_length=1,
        max_length=40,
        description="values to reproduce: e.g. "
        "fold_speed=74.811:200, base_frequency@125=3.896, hopf_type=subcritical; repeat",
        json_schema_extra={"example": [{"quantity": "hopf_speed", "value": 82.6}]},
    )
    prior: float = Field(0.0, ge=0, le=1e6, description="weight of the pull toward the base")
    v_min: Speed = Field(40.0, description="lowest speed [m/s]")
    v_max: Speed = Field(140.0, description="highest speed [m/s]")
    max_evaluations: int = Field(200, ge=2, le=10_000, description="the optimiser's budget")
    tolerance: float = Field(1e-10, gt=0, lt=1, description="the optimiser's ftol, xtol, gtol")
    search: SearchSpec | None = Field(
        None,
        description="a global stage before the least squares: differential evolution "
        "(population, generations, seed; stage: the other targets' cost above which a "
        "candidate's motion targets are not computed)",
    )

    @field_validator("v_max")
    @classmethod
    def _range(cls, v_max: float, info: ValidationInfo) -> float:
        return above_v_min(v_max, info)

    @model_validator(mode="after")
    def _core_rules(self) -> CalibrationOptions:
        core_rule(validate, self)
        return self


CalibrationOptions.__doc__ = (
    (CalibrationOptions.__doc__ or "")
    + " Quantities: "
    + "; ".join(f"{n} [{q.unit}]: {q.meaning}" for n, q in QUANTITIES.items())
)


def request_record(options: CalibrationOptions) -> dict[str, Any]:
    """The request as a calibration document records it (``request``): the options' fields,
    a target's protocol only where given, no search where there is none."""
    data = options.model_dump(mode="json")
    data["targets"] = [
        {k: v for k, v in target.items() if k != "protocol" or v is not None}
        for target in data["targets"]
    ]
    if data["search"] is None:
        del data["search"]
    return data


# The speeds searched where a caller names none: a calibration's.
_SPEEDS = CalibrationOptions.model_fields


def model_quantities(
    params: BogieParams,
    targets: Sequence[str | Target],
    v_min: float = _SPEEDS["v_min"].default,
    v_max: float = _SPEEDS["v_max"].default,
) -> dict[str, Any]:
    """The bifurcation values of the model with ``params`` that ``targets`` ask for (quantity
    names, or :class:`Target` for base frequencies), keyed by :attr:`Target.key`, searching
    the speeds ``[v_min, v_max]``. ``hopf_type`` adds ``hopf_cycle_offset`` [m/s]: V - V_A of
    the cycle of 0.1 mm; the branch point's quantities add ``branch_point_kind``, and a
    branch_point_kind target ``branch_point_kind_lead`` (see :func:`_kind_lead`). Raises
    :class:`UnreachableError` naming a quantity the model does not have there; the
    continuation stops as soon as it has them all."""
    wanted = [t if isinstance(t, Target) else _named(t) for t in targets]
    names = {t.quantity for t in wanted}
    try:
        hopf = hopf_point(params, StationaryOptions(v_min=v_min, v_max=v_max))
    except BogieError as exc:
        raise UnreachableError("hopf_speed", str(exc)) from None
    found: dict[str, Any] = {"hopf_speed": hopf.value, "hopf_frequency": hopf.frequency_hz}
    if "hopf_type" in names:
        direction = hopf_type(params, hopf)
        found["hopf_type"] = direction.kind
        found["hopf_cycle_offset"] = direction.cycle_slope * 1e-4
    speeds = sorted(t.speed for t in wanted if t.speed is not None)
    kind = next((str(t.value) for t in wanted if t.quantity == "branch_point_kind"), None)
    if names & {*_FOLD, *_BRANCH_POINT, *_BEYOND_D, SYMMETRY_MARGIN} or speeds or kind:
        found.update(_branch_quantities(params, hopf, names, speeds, kind, v_min, v_max))
    keys = [t.key for t in wanted]
    if "hopf_type" in names:
        keys.append("hopf_cycle_offset")
    if names & {*_BRANCH_POINT, "branch_point_kind", *_BEYOND_D, SYMMETRY_MARGIN}:
        keys.append("branch_point_kind")
    if names & _BEYOND_D:
        keys += sorted(_CURVATURE)
    if kind:
        keys.append("branch_point_kind_lead")
    return {key: found[key] for key in dict.fromkeys(keys)}


def motion_quantities(
    params: BogieParams, targets: Sequence[Target], v_min: float = _SPEEDS["v_min"].default
) -> dict[str, Any]:
    """The motion targets' quantities of the model with ``params`` (see
    :mod:`bogie.studies.motion_targets`), keyed by :attr:`Target.key`: an attractor's class,
    a hysteresis end with ``<key>_precision`` [m/s], a Lyapunov exponent's mean with
    ``<key>_spread`` [1/s]. Targets sharing a path or trajectories share their computation.
    Raises :class:`UnreachableError` where a down path never turns symmetric."""
    found: dict[str, Any] = {}
    attractors = [t for t in targets if t.quantity == ATTRACTOR]
    for _, on_path in group(attractors, lambda t: path_key(_speed(t), t.motion)):
        classes = attractor_classes(params, [_speed(t) for t in on_path], on_path[0].motion)
        found.update({t.key: classes[_speed(t)] for t in on_path})
    for target in (t for t in targets if t.quantity in PATH_ENDS):
        try:
            end, precision = path_end(params, target.quantity, _speed(target), target.motion, v_min)
        except LookupError as exc:
            raise UnreachableError(target.key, str(exc)) from None
        found.update({target.key: end, f"{target.key}_precision": precision})
    spectra = [t for t in targets if t.quantity == LYAPUNOV]
    for _, sharing in group(spectra, lambda t: spectrum_key(_speed(t), t.motion)):
        count = max(t.motion.exponent for t in sharing)
        exponents = lyapunov_exponents(params, _speed(sharing[0]), sharing[0].motion, count)
        for target in sharing:
            mean, spread = mean_and_spread([e[target.motion.exponent - 1] for e in exponents])
            found.update({target.key: mean, f"{target.key}_spread": spread})
    return found


def _speed(target: Target) -> float:
    assert target.speed is not None
    return float(target.speed)


def _named(quantity: str) -> Target:
    if quantity == "base_frequency":
        raise InputError("base_frequency needs its speed: ask with a Target")
    value = {
        "hopf_type": "subcritical",
        "branch_point_kind": SYMMETRY_BREAKING,
        "branch_point_criticality": "subcritical",
    }
    return Target(quantity, value.get(quantity, 1.0))


def _branch_quantities(
    params: BogieParams,
    hopf: Any,
    names: set[str],
    speeds: list[float],
    kind: str | None,
    v_min: float,
    v_max: float,
) -> dict[str, Any]:
    """C, D and the base frequencies from the branch from the Hopf point (branch 0); with
    ``kind`` (a branch_point_kind target) the branch goes on past D as far as the test needs."""
    # The branch as the continuation follows it by default, in the calibration's speeds.
    branch = ContinuationOptions(v_min=v_min, v_max=v_max)
    settings = branch_settings(branch)
    need_d = bool(names & {*_BRANCH_POINT, *_BEYOND_D, SYMMETRY_MARGIN}) or kind is not None
    margins: list[tuple[float, float]] = []  # (speed, 1 + half multiplier) from C to D
    start: Start | None = None
    fold: OrbitPoint | None = None
    end: OrbitPoint | None = None  # where the stable symmetric cycles end: D
    lead: float | None = None  # the kind test's signed distance (see _kind_lead)
    previous: OrbitPoint | None = None
    frequencies: dict[float, float] = {}
    reason = "the branch leaves the speed range"
    try:
        start = start_from_hopf(params, branch, hopf=hopf, settings=settings)
        for point in follow_branch(start, settings, section=SECTIONS):
            special = point.special
            if fold is None:
                fold = point if is_critical_fold(point) else None
            elif previous is not None:
                for speed in speeds:  # the symmetric cycles from C on (stable up to D)
                    if speed not in frequencies and min(
                        previous.value, point.value
                    ) <= speed <= max(previous.value, point.value):
                        frequencies[speed] = 1.0 / _cycle_at(
                            params, previous, point, speed, settings
                        )
                if end is None and point.stable:
                    margins.append((point.value, _symmetry_margin(point)))
                if (
                    end is None
                    and special is not None
                    and special.kind in _ENDS
                    and special.stable_before
                    and not special.stable_after
                ):
                    end = point
                elif end is not None and kind is not None and lead is None:
                    lead = _kind_lead(end, point, kind)
            previous = point
            if (
                fold is not None
                and (end is not None or not need_d)
                and (kind is None or lead is not None)
                and all(s in frequencies for s in speeds)
            ):
                break
    except BogieError as exc:
        reason = f"the continuation from the Hopf point stopped: {exc}"
    found: dict[str, Any] = {}
    if fold is None:
        raise UnreachableError(
            "fold_speed", f"no fold of cycles C in [{v_min}, {v_max}] m/s ({reason})"
        )
    found.update(
        fold_speed=fold.value, fold_period=fold.period, fold_amplitude=max_abs_yw1(params, fold)
    )
    if need_d:
        if end is None:
            raise UnreachableError(
                "branch_point_speed",
                f"the stable symmetric cycles from C = {fold.value:.4f} "
                f"m/s do not end below {v_max} m/s ({reason})",
            )
        assert end.special is not None
        found.update(
            branch_point_speed=end.value,
            branch_point_period=end.period,
            branch_point_amplitude=max_abs_yw1(params, end),
            branch_point_kind=end.special.kind,
        )
        if kind is not None:
            if lead is None:  # the branch ended first: as if the asked kind came there
                met = end.special.kind == kind
                lead = KIND_MARGIN if met else -(v_max - end.value) / end.value
            found["branch_point_kind_lead"] = lead
        if SYMMETRY_MARGIN in names:
            below = [m for v, m in margins if v < end.value * (1 - MARGIN_GAP)]
            found[SYMMETRY_MARGIN] = float(min(below, default=1.0))
        if names & _BEYOND_D:
            assert start is not None
            found.update(_beyond_d(start, end, settings, names))
    for speed in speeds:
        if speed not in frequencies:
            raise UnreachableError(
                f"base_frequency@{speed:g}",
                f"the branch from the Hopf point has no symmetric cycle at {speed} m/s after C "
                f"({reason})",
            )
        found[f"base_frequency@{speed:g}"] = frequencies[speed]
    return found


def _symmetry_margin(point: OrbitPoint) -> float:
    """1 + the most negative real half-period multiplier of a symmetric cycle (1 if none):
    how far it is from a symmetry-breaking point."""
    half = point.half_multipliers
    if half is None:
        return 1.0
    real = [m.real for m in half if abs(m.imag) < 1e-9 and m.real < 0]
    return 1.0 + min(real, default=0.0)


def _beyond_d(
    first: Start, end: OrbitPoint, settings: OrbitSettings, names: set[str]
) -> dict[str, Any]:
    """The quantities of the asymmetric cycles born at D (``end``, on the branch ``first``
    starts): the branch_point_curvature, the pitchfork's normal-form coefficient over their
    first CURVATURE_POINTS, relative to V_D, per mm^2 of asymmetry (its components in mm,
    mrad, mm/s, mrad/s), with its sign as the criticality; and, where asked, V_E, the first
    loss of their stability (V_D where they are born below D: unstable)."""
    assert end.special is not None
    quantity = "branch_point_curvature" if names & _CURVATURE else ASYMMETRIC_END
    if end.special.kind != SYMMETRY_BREAKING:
        raise UnreachableError(
            quantity,
            f"the stable symmetric cycles end at "
            f"{end.value:.4f} m/s by {end.special.kind}, not by a "
            "symmetry-breaking point",
        )
    followed = f"the asymmetric cycles born at {end.value:.4f} m/s could not be followed"
    try:
        _, child = switch_at(end, first.shooting, settings)
        points = follow_branch(child, settings, section=SECTIONS)
        branch = list(itertools.islice(points, CURVATURE_POINTS))
        k = pitchfork_curvature(end, branch, child.shooting, CURVATURE_POINTS)
    except (BogieError, np.linalg.LinAlgError) as exc:
        raise UnreachableError(quantity, f"{followed}: {exc}") from None
    scale = first.shooting.scale[: first.shooting.n]
    assert np.all(scale == scale[0])  # (one scale for all components: the asymmetry in it)
    curvature = k * (1e-3 / float(scale[0])) ** 2 / end.value  # per mm^2 of asymmetry
    found: dict[str, Any] = {
        "branch_point_curvature": curvature,
        "branch_point_criticality": "supercritical" if curvature > 0 else "subcritical",
    }
    if ASYMMETRIC_END in names:
        try:
            found[ASYMMETRIC_END] = (
                _stability_lost(end, itertools.chain(branch, points))
                if curvature > 0
                else end.value
            )
        except BogieError as exc:
            raise UnreachableError(ASYMMETRIC_END, f"{followed}: {exc}") from None
    return found


def _stability_lost(end: OrbitPoint, branch: Iterable[OrbitPoint]) -> float:
    """The speed [m/s] of the first special point on the stable asymmetric ``branch`` born at
    ``end`` (D) where the cycles lose their stability."""
    for point in itertools.islice(branch, ASYMMETRIC_POINTS):
        special = point.special
        if special is not None and special.stable_before and not special.stable_after:
            return point.value
    raise UnreachableError(
        ASYMMETRIC_END,
        f"the asymmetric cycles born at {end.value:.4f} m/s stay stable over "
        f"{ASYMMETRIC_POINTS} points or to the end of the speed range",
    )


def _kind_lead(end: OrbitPoint, point: OrbitPoint, kind: str) -> float | None:
    """The branch_point_kind test at a point after D (None: go on): how far ahead of the
    other kinds, relative to V_D, the asked ``kind`` ends the stable symmetric cycles.
    Positive (at most KIND_MARGIN) when D is of that kind and no other of ``_ENDS`` follows
    within KIND_MARGIN; negative when another kind ends them and the asked one follows."""
    assert end.special is not None
    special = point.special
    distance = (point.value - end.value) / end.value
    if end.special.kind == kind:
        if special is not None and special.kind in _ENDS and special.kind != kind:
            return min(abs(distance), KIND_MARGIN)
        return KIND_MARGIN if abs(distance) > KIND_MARGIN else None
    if special is not None and special.kind == kind:
        return -abs(distance)
    return None


def _cycle_at(
    params: BogieParams, a: OrbitPoint, b: OrbitPoint, speed: float, settings: OrbitSettings
) -> float:
    """The period [s] of the cycle at ``speed`` between the branch points ``a`` and ``b``,
    corrected at that speed from their interpolation."""
    s = (speed - a.value) / (b.value - a.value) if b.value != a.value else 0.0
    guess = (1 - s) * a.state + s * b.state
    period = (1 - s) * a.period + s * b.period
    start = start_from_guess(
        BOGIE,
        params.to_vector(1.0),
        0,
        guess,
        period,
        speed,
        state_scale=STATE_SCALE,
        settings=settings,
    )
    return float(start.corrected.z[BOGIE.dimension])


@dataclass(frozen=True)
class Problem:
    """Everything an evaluation needs (it pickles, to run in worker processes)."""

    params: BogieParams
    unknowns: tuple[Unknown, ...]
    targets: tuple[Target, ...]
    v_min: float
    v_max: float
    prior: float
    u_base: tuple[float, ...]

    def values(self, u: Sequence[float] | NDArray[np.float64]) -> dict[str, float]:
        return {k.name: k.from_u(float(v)) for k, v in zip(self.unknowns, u, strict=True)}

    def residuals(
        self, found: Mapping[str, Any], u: Sequence[float] | NDArray[np.float64]
    ) -> list[float]:
        """The targets' residuals, then the prior's."""
        out = [self.residual(target, found) for target in self.targets]
        if self.prior:
            out += [self.prior * (float(v) - b) for v, b in zip(u, self.u_base, strict=True)]
        return out

    def residual(self, target: Target, found: Mapping[str, Any]) -> float:
        """One target's residual (the module docstring)."""
        weight = target.weight
        if found.get(f"{target.key}_skipped"):  # (a search's candidate far from the rest)
            return weight * SKIPPED_RESIDUAL
        if target.quantity in ("hopf_type", "branch_point_criticality"):
            side = 1.0 if target.value == "supercritical" else -1.0
            if target.quantity == "hopf_type":
                lead, margin = side * found["hopf_cycle_offset"] / found["hopf_speed"], TYPE_MARGIN
            else:
                lead, margin = side * found["branch_point_curvature"], CRITICALITY_MARGIN
            return weight * max(0.0, margin - lead) / margin
        if target.quantity == SYMMETRY_MARGIN:
            value = float(target.value)
            return weight * max(0.0, value - found[target.key]) / value
        if target.quantity == "branch_point_kind":
            lead = found["branch_point_kind_lead"]
            return weight * max(0.0, KIND_MARGIN - lead) / KIND_MARGIN
        if target.quantity == ATTRACTOR:
            asked = AttractorClass.parse(target.value)
            return weight * asked.mismatch(AttractorClass.parse(found[target.key]))
        if target.quantity == LYAPUNOV:
            tolerance = max(found[f"{target.key}_spread"], LYAPUNOV_FLOOR)
            return weight * (found[target.key] - float(target.value)) / tolerance
        value = float(target.value)
        return weight * (found[target.key] - value) / value


def evaluate(problem: Problem, u: NDArray[np.float64]) -> tuple[list[float], dict[str, Any]]:
    """The residuals at the scaled unknowns ``u`` and the payload kept of the evaluation."""
    return evaluate_staged(problem, None, u)


def evaluate_staged(
    problem: Problem, stage: float | None, u: NDArray[np.float64]
) -> tuple[list[float], dict[str, Any]]:
    """As :func:`evaluate`, but the motion targets (the costly ones) are computed only where
    the other targets' cost (their squared residuals summed) is at most ``stage`` (None:
    always); elsewhere each is ``<key>_skipped`` and its residual SKIPPED_RESIDUAL times its
    weight, so that a search ranks the candidates near the rest first."""
    values = problem.values(u)
    params = problem.params.replace(**values)
    motion = [t for t in problem.targets if t.quantity in MOTION_QUANTITIES]
    others = [t for t in problem.targets if t.quantity not in MOTION_QUANTITIES]
    found = model_quantities(params, others, problem.v_min, problem.v_max) if others else {}
    if (
        motion
        and stage is not None
        and sum(problem.residual(t, found) ** 2 for t in others) > stage
    ):
        found.update({f"{t.key}_skipped": True for t in motion})
    else:
        found.update(motion_quantities(params, motion, problem.v_min))
    return problem.residuals(found, u), {"values": values, "quantities": found}


@dataclass(frozen=True)
class Evaluation:
    """One run of the model, as streamed: the unknowns' values, the quantities there, the
    targets' residuals (None where the model could not be evaluated: ``failure`` says why)."""

    index: int
    purpose: str  # "start", "step", "jacobian" or "sensitivity"
    u: tuple[float, ...]
    values: dict[str, float]
    quantities: dict[str, Any]
    residuals: dict[str, float] | None
    vector: tuple[float, ...]  # what the optimiser saw (targets, then the prior)
    failure: str | None = None
    stored: bool = False

    @property
    def cost(self) -> float:
        return float(np.sum(np.square(self.vector)))

    def as_dict(self) -> dict[str, Any]:
        return {
            "type": "evaluation",
            "index": self.index,
            "purpose": self.purpose,
            "u": list(self.u),
            "values": self.values,
            "quantities": self.quantities,
            "residuals": self.residuals,
            "vector": list(self.vector),
            "cost": self.cost,
            "failure": self.failure,
        }


@dataclass(frozen=True)
class Calibration:
    """The answer: the fitted parameters and what the fit says about them (module
    docstring); ``converged``: the optimiser stopped on its tolerance, not on its budget."""

    params: BogieParams
    unknowns: list[dict[str, Any]]
    targets: list[dict[str, Any]]
    converged: bool
    message: str
    evaluations: int
    cost: float
    sensitivity: list[list[float]]
    singular_values: list[float]
    unidentified: list[dict[str, Any]]
    settings: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "type": "calibration",
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "converged": self.converged,
            "message": self.message,
            "evaluations": self.evaluations,
            "cost": self.cost,
            "params": self.params.model_dump(),
            "unknowns": self.unknowns,
            "targets": self.targets,
            "sensitivity": {
                "targets": [t["key"] for t in self.targets if t["quantity"] not in _NOT_RELATIVE],
                "unknowns": [u["name"] for u in self.unknowns],
                "matrix": self.sensitivity,
            },
            "singular_values": self.singular_values,
            "unidentified": self.unidentified,
            "settings": self.settings,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Calibration:
        """The result read back from its record (:meth:`as_dict`) or from a finished
        ``bogie.calibration`` document, whose ``evaluations`` lists the evaluation records
        instead of counting the optimiser's (:func:`fit_evaluations` counts them there)."""
        if data.get("format") != FORMAT or data.get("version") != FORMAT_VERSION:
            raise InputError(
                f"not a {FORMAT} version {FORMAT_VERSION} document: format "
                f"{data.get('format')!r}, version {data.get('version')!r}"
            )
        if data.get("finished") is False:
            raise InputError("the calibration has not finished: its document holds no result")
        evaluations = data["evaluations"]
        return cls(
            params=BogieParams(**data["params"]),
            unknowns=list(data["unknowns"]),
            targets=list(data["targets"]),
            converged=data["converged"],
            message=data["message"],
            evaluations=evaluations
            if isinstance(evaluations, int)
            else fit_evaluations(evaluations),
            cost=data["cost"],
            sensitivity=data["sensitivity"]["matrix"],
            singular_values=data["singular_values"],
            unidentified=data["unidentified"],
            settings=dict(data["settings"]),
        )


def fit_evaluations(records: Sequence[Mapping[str, Any]]) -> int:
    """The least squares' evaluations (:attr:`Calibration.evaluations`) among the evaluation
    records of a calibration, in the order :func:`calibrate` yields them: without a search,
    all of them (the start is the least squares' first); with one, those after the search's,
    and the start before them where the least squares began there (it is yielded once, first,
    so the first after the search is then no start)."""
    purposes = [r["purpose"] for r in records if is_evaluation(r)]
    if "search" not in purposes:
        return len(purposes)
    after = purposes[len(purposes) - purposes[::-1].index("search") :]
    return len(after) + (0 if after[:1] == ["start"] else 1)


def calibration_document(
    request: Mapping[str, Any], records: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """The ``bogie.calibration`` document (``bogie calibrate --out``, the service's result):
    the result's fields (:meth:`Calibration.as_dict`) once the fit has ended (``finished``),
    the request (:func:`request_record`) and every evaluation record."""
    result = next((r for r in records if r.get("type") == "calibration"), None)
    head = (
        dict(result)
        if result is not None
        else {"type": "calibration", "format": FORMAT, "version": FORMAT_VERSION}
    )
    evaluations = [dict(r) for r in records if is_evaluation(r)]
    return {
        **head,
        "finished": result is not None,
        "request": dict(request),
        "evaluations": evaluations,
    }


def is_evaluation(record: Mapping[str, Any]) -> bool:
    return record.get("type") == "evaluation"


def light_evaluation(record: dict[str, Any]) -> dict[str, Any]:
    """A record as the rest of a calibration document reads it: an evaluation only as one
    (the evaluations are written one by one)."""
    return {"type": "evaluation"} if is_evaluation(record) else record


def evaluations_csv_rows(records: Sequence[Mapping[str, Any]]) -> Iterator[list[Any]]:
    """The evaluations as CSV rows, the header first: index, purpose, cost, failure, the
    unknowns' values, the quantities, the targets' residuals."""
    evaluations = [r for r in records if is_evaluation(r)]
    if not evaluations:
        return
    names = list(evaluations[0]["values"])
    quantities = list(next((e["quantities"] for e in evaluations if e["quantities"]), {}))
    keys = list(next((e["residuals"] for e in evaluations if e["residuals"]), {}))
    yield [
        "index",
        "purpose",
        "cost",
        "failure",
        *names,
        *quantities,
        *(f"residual_{k}" for k in keys),
    ]
    for e in evaluations:
        found, residuals = e["quantities"], e["residuals"] or {}
        yield [
            e["index"],
            e["purpose"],
            f"{e['cost']:.10g}",
            e["failure"] or "",
            *(f"{e['values'][n]:.12g}" for n in names),
            *(_cell(found.get(q)) for q in quantities),
            *(_cell(residuals.get(k)) for k in keys),
        ]


def _cell(value: Any) -> str:
    return "" if value is None else f"{value:.12g}" if isinstance(value, float) else str(value)


def validate(options: CalibrationOptions) -> None:
    """Raise :class:`InputError` naming what is wrong with a calibration request: the rules
    across its fields and with its bogie (each field's own are the options model's)."""
    params = options.params.build()
    unknowns = [u.build() for u in options.unknowns]
    targets = [t.build() for t in options.targets]
    v_min, v_max = options.v_min, options.v_max
    for target in (t for t in targets if t.quantity in MOTION_QUANTITIES):
        start = target.motion.start
        for what, speed in (("speed", target.speed), ("protocol.start", start)):
            if speed is not None and not v_min <= speed <= v_max:
                raise InputError(
                    f"the {what} of the target {target.key}, {speed:g} m/s, is outside the "
                    f"calibration's speeds [{v_min:g}, {v_max:g}]"
                )
    for what, listed in (
        ("unknowns", [u.name for u in unknowns]),
        ("targets", [t.key for t in targets]),
    ):
        if len(set(listed)) != len(listed):
            raise InputError(f"the {what} must differ; got {listed}")
    for unknown in unknowns:
        base = getattr(params, unknown.name)
        if not unknown.low <= base <= unknown.high:
            raise InputError(
                f"the base value of {unknown.name}, {base:g}, is outside its bounds "
                f"[{unknown.low:g}, {unknown.high:g}]"
            )
        for bound in (unknown.low, unknown.high):  # every trial a valid bogie
            try:
                params.replace(**{unknown.name: bound})
            except ParameterError as exc:
                raise InputError(
                    f"the bounds of {unknown.name} must lie in its physical range: {exc}"
                ) from None
    if all(t.quantity in _CONSTRAINTS for t in targets):
        raise InputError(
            f"{' and '.join(_CONSTRAINTS)} are constraints: give at least one other target"
        )


def calibrate(
    options: CalibrationOptions,
    *,
    executor: Executor | None = None,
    step: float = 1e-4,
    resume: Sequence[Mapping[str, Any]] = (),
) -> Iterator[Evaluation | Calibration]:
    """Fit the options' ``unknowns`` (starting from their values in the options' bogie: the
    options' rules tie the unknowns' bounds to it) so that the model with its other
    parameters reproduces the ``targets`` in the least-squares sense, searching the speeds
    ``[v_min, v_max]``. Yields every :class:`Evaluation` as it is made, then the
    :class:`Calibration`. ``resume``: evaluation records (``as_dict``) of an earlier run of
    the same request, taken instead of computed again. ``max_evaluations`` bounds the
    optimiser's; the central differences at the answer come on top (two per unknown).
    ``search``: a global stage first (:class:`SearchSpec`; its evaluations' purpose
    "search"), the least squares starting from its best candidate. ``step``: the finite
    differences' step in the scaled unknowns.

    Raises :class:`InputError` where the model cannot be evaluated: a target it cannot reach
    from the start (before anything is yielded) unless a search comes first; then the start
    is an evaluation that failed, and the error comes only if every candidate failed too.
    (A bad request is refused by the options.)"""
    problem = _problem(options)
    search, n = options.search, len(problem.unknowns)
    u_base = problem.u_base
    stored = [r for r in resume if r.get("type") == "evaluation"]
    known = {tuple(r["u"]): _trial(r) for r in stored if r["purpose"] != "search"}
    index = 0
    made_start = u_base not in known
    if made_start:
        try:
            known[u_base] = _start(problem, executor)
        except InputError as exc:
            if search is None:
                raise
            # A search may start where the model has no answer (its best candidate will).
            residuals = (UNREACHED_RESIDUAL,) * _residual_count(problem)
            known[u_base] = Trial(u_base, residuals, None, "start", str(exc))
        yield _evaluation(problem, known[u_base], index)
        index += 1
    failure_residual = 10.0 * max(1.0, *(abs(r) for r in known[u_base].residuals))
    u_first = u_base
    if search is not None:
        searched = {tuple(r["u"]): _trial(r) for r in stored if r["purpose"] == "search"}
        candidates = global_search(
            (evaluate_staged, (problem, search.stage)),
            u_base,
            [0.0] * n,
            [1.0] * n,
            executor=executor,
            population=search.population,
            generations=search.generations,
            seed=search.seed,
            failure_residual=failure_residual,
            known=searched,
        )
        for candidate in candidates:
            if isinstance(candidate, SearchResult):
                u_first = candidate.u
                break
            yield _evaluation(problem, candidate, index)
            index += 1
    if u_first in known and known[u_first].failure is not None:
        raise InputError(
            f"the model cannot be evaluated at any candidate of the search, nor at "
            f"the start ({known[u_first].failure})"
        )
    fit = least_squares_fit(
        (evaluate, (problem,)),
        u_first,
        [0.0] * n,
        [1.0] * n,
        executor=executor,
        max_evaluations=options.max_evaluations,
        step=step,
        tolerance=options.tolerance,
        failure_residual=failure_residual,
        known=known,
    )
    settings = {
        "v_min": options.v_min,
        "v_max": options.v_max,
        "prior": options.prior,
        "step": step,
        "max_evaluations": options.max_evaluations,
        "tolerance": options.tolerance,
        **({} if search is None else {"search": search.model_dump()}),
    }
    for item in fit:
        if isinstance(item, FitResult):
            yield _calibration(problem, item, settings)
            return
        if made_start and item.u == u_base and u_first == u_base:
            continue  # the start, made (and yielded) above
        yield _evaluation(problem, item, index)
        index += 1


def _problem(options: CalibrationOptions) -> Problem:
    params = options.params.build()
    unknowns = tuple(u.build() for u in options.unknowns)
    targets = tuple(t.build() for t in options.targets)
    u_base = tuple(u.to_u(getattr(params, u.name)) for u in unknowns)
    v_min, v_max = options.v_min, options.v_max
    return Problem(params, unknowns, targets, v_min, v_max, options.prior, u_base)


def _residual_count(problem: Problem) -> int:
    return len(problem.targets) + (len(problem.unknowns) if problem.prior else 0)


def _start(problem: Problem, executor: Executor | None) -> Trial:
    """The evaluation at the base values, or the InputError saying why there is none."""
    stream = (executor or SerialExecutor()).stream([Task(_start_task, (problem,))])
    try:
        (_, (outcome, *details)), *_ = list(stream)
    finally:
        getattr(stream, "close", lambda: None)()
    if outcome == "unreachable":
        quantity, reason = details
        raise InputError(f"the target {quantity} cannot be computed from the start: {reason}")
    if outcome == "failed":
        raise InputError(f"the model cannot be evaluated at the start: {details[0]}")
    residuals, payload = details
    return Trial(problem.u_base, tuple(residuals), payload, "start")


def _start_task(problem: Problem) -> Iterator[tuple[Any, ...]]:
    """In a worker: the start's evaluation, or why there is none."""
    try:
        yield ("done", *evaluate(problem, np.asarray(problem.u_base)))
    except UnreachableError as exc:
        yield "unreachable", exc.quantity, exc.reason
    except BogieError as exc:
        yield "failed", str(exc)


def _trial(record: Mapping[str, Any]) -> Trial:
    payload = {"values": record["values"], "quantities": record["quantities"]}
    return Trial(
        tuple(record["u"]),
        tuple(record["vector"]),
        payload,
        record["purpose"],
        record.get("failure"),
    )


def _evaluation(problem: Problem, trial: Trial, index: int) -> Evaluation:
    payload = trial.payload or {"values": problem.values(trial.u), "quantities": {}}
    residuals = None
    if trial.failure is None:
        keys = [t.key for t in problem.targets]
        residuals = dict(zip(keys, trial.residuals[: len(keys)], strict=True))
    return Evaluation(
        index,
        trial.purpose,
        trial.u,
        payload["values"],
        payload["quantities"],
        residuals,
        trial.residuals,
        trial.failure,
        trial.stored,
    )


def _calibration(problem: Problem, result: FitResult, settings: dict[str, Any]) -> Calibration:
    values = problem.values(result.u)
    found = result.payload["quantities"]
    targets = []
    for target, residual in zip(problem.targets, result.residuals, strict=False):
        computed = found[target.key]
        entry: dict[str, Any] = {
            "key": target.key,
            "quantity": target.quantity,
            "speed": target.speed,
            "unit": QUANTITIES[target.quantity].unit,
            "value": target.value,
            "weight": target.weight,
            "computed": computed,
            "residual": residual,
            "relative_error": None
            if target.quantity in _NOT_RELATIVE
            else (computed - float(target.value)) / float(target.value),
        }
        if target.protocol is not None:
            entry["protocol"] = target.as_dict()["protocol"]
        if target.quantity in (*_CONSTRAINTS, ATTRACTOR):
            entry["met"] = (
                residual == 0.0 if target.quantity == ATTRACTOR else (computed == target.value)
            )
            entry["margin_met"] = residual == 0.0
        if target.quantity == SYMMETRY_MARGIN:
            entry["met"] = computed >= float(target.value)
        if target.quantity in (*PATH_ENDS, LYAPUNOV):
            extra = "precision" if target.quantity in PATH_ENDS else "spread"
            entry[extra] = found[f"{target.key}_{extra}"]
        if target.quantity == "hopf_type":
            entry["cycle_offset"] = found["hopf_cycle_offset"]
        if target.quantity == "branch_point_kind":
            entry["lead"] = found["branch_point_kind_lead"]
        targets.append(entry)
    unknowns = []
    for unknown, u, u0 in zip(problem.unknowns, result.u, problem.u_base, strict=True):
        at = "low" if u <= AT_BOUND else "high" if u >= 1 - AT_BOUND else None
        unknowns.append(
            {
                "name": unknown.name,
                "low": unknown.low,
                "high": unknown.high,
                "scale": "log" if unknown.log else "linear",
                "start": unknown.from_u(u0),
                "fitted": values[unknown.name],
                "at_bound": at,
            }
        )
    sensitivity, singular, unidentified = _identifiability(problem, result, found, values)
    return Calibration(
        problem.params.replace(**values),
        unknowns,
        targets,
        converged=result.status > 0,
        message=result.message,
        evaluations=result.evaluations,
        cost=float(np.sum(np.square(result.residuals))),
        sensitivity=sensitivity,
        singular_values=singular,
        unidentified=unidentified,
        settings=settings,
    )


def _identifiability(
    problem: Problem, result: FitResult, found: Mapping[str, Any], values: Mapping[str, float]
) -> tuple[list[list[float]], list[float], list[dict[str, Any]]]:
    """The sensitivities d ln(quantity) / d ln(parameter) at the answer (rows: the targets
    but the constraints), the singular values of the weighted ones, and the
    combinations (unit vectors in d ln(parameter)) they leave free."""
    equal = [i for i, t in enumerate(problem.targets) if t.quantity not in _NOT_RELATIVE]
    d_u = np.array([k.d_u(values[k.name]) for k in problem.unknowns])
    weights = np.array([problem.targets[i].weight for i in equal])
    # residual = weight * (q - value) / value: d ln q / du = J * value / (weight * q).
    scale = np.array(
        [
            float(problem.targets[i].value)
            / (problem.targets[i].weight * found[problem.targets[i].key])
            for i in equal
        ]
    )
    sensitivity = result.jacobian[equal] * scale[:, None] * d_u[None, :]
    _, singular, vt = np.linalg.svd(sensitivity * weights[:, None], full_matrices=True)
    top = float(singular[0]) if singular.size and singular[0] > 0 else 1.0
    levels = np.zeros(vt.shape[0])
    levels[: singular.size] = singular
    unidentified = []
    for k in range(vt.shape[0]):
        if levels[k] <= IDENTIFIED * top:
            vector = vt[k] / vt[k][np.argmax(np.abs(vt[k]))]
            combination = {
                u.name: float(c)
                for u, c in zip(problem.unknowns, vector, strict=True)
                if abs(c) > 1e-3
            }
            unidentified.append({"singular_value": float(levels[k]), "combination": combination})
    return sensitivity.tolist(), [float(s) for s in singular], unidentified
