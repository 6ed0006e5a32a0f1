"""The request of a calibration: the command line's forms of an unknown and a target, the
options' models (:class:`CalibrationOptions`, the JSON object of ``bogie calibrate --spec``
and the body of the service's calibration job), their rules across fields (:func:`validate`)
and the request as a calibration document records it (:func:`request_record`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from bogie.errors import InputError, ParameterError
from bogie.studies.calibrate.quantities import _CONSTRAINTS, QUANTITIES, Target
from bogie.studies.calibrate.unknown import Unknown
from bogie.studies.motion_targets import MOTION_QUANTITIES, PROTOCOL_KEYS
from bogie.studies.options import Flags, Speed, Strict, StudyOptions, above_v_min, core_rule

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
