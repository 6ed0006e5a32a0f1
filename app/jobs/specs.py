"""What a client may ask for: the four job kinds as validated request models (one
discriminated union, ``JobCreate``), with the settings the CLI takes.

Field ranges are checked here; the limits that depend on the server's settings (number of
speeds, integrated time, continuation points) by :func:`limit_errors`, before any work starts.
Both report errors in FastAPI's 422 format, with the field's location and the allowed range.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import fields
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from app.settings import Settings
from bogie import BogieParams, presets
from bogie.dynamics.classify import ClassifyOptions
from bogie.dynamics.sweep import refinement_width
from bogie.errors import BogieError
from bogie.model.params import PARAMETER_NAMES
from bogie.model.system import state
from bogie.studies.calibrate import Request, Target, Unknown
from bogie.studies.sweep import speed_grid

StateName = Literal[  # bogie.model.system.STATE_NAMES (a test checks they agree)
    "yw1", "yw2", "psw1", "psw2", "yt", "pst", "pht",
    "dyw1", "dyw2", "dpsw1", "dpsw2", "dyt", "dpst", "dpht",
]  # fmt: skip
Speed = Annotated[float, Field(gt=0, le=1000, description="forward speed [m/s]")]
Seconds = Annotated[float, Field(ge=0, le=1e5, description="[s]")]
Tolerance = Annotated[float, Field(ge=1e-14, le=1e-3)]
Method = Literal["DOP853", "DOP5"]
# bogie.studies.calibrate.QUANTITIES (a test checks they agree)
Quantity = Literal[
    "hopf_speed", "hopf_frequency", "hopf_type", "fold_speed", "fold_period", "fold_amplitude",
    "branch_point_speed", "branch_point_period", "branch_point_amplitude", "branch_point_kind",
    "base_frequency",
]  # fmt: skip
# bogie.dynamics.branching.SWITCHES (a test checks they agree)
Switch = Literal["none", "D", "PD", "all"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class ParamsSpec(_Strict):
    """The bogie's parameters: a preset plus overrides (names and units of the spec)."""

    preset: str = Field("reference", description="preset name (GET /presets)")
    overrides: dict[str, float] = Field(
        default_factory=dict, description="parameter values replacing the preset's"
    )

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, name: str) -> str:
        if name not in presets.names():
            raise ValueError(f"unknown preset {name!r}; known: {', '.join(presets.names())}")
        return name

    @field_validator("overrides")
    @classmethod
    def _valid_overrides(cls, overrides: dict[str, float], info: ValidationInfo) -> dict:
        unknown = sorted(set(overrides) - set(PARAMETER_NAMES))
        if unknown:
            raise ValueError(f"unknown parameters {unknown}; known: {', '.join(PARAMETER_NAMES)}")
        preset = info.data.get("preset")
        if preset is not None:
            try:
                presets.get(preset).replace(**overrides)
            except BogieError as exc:
                raise ValueError(str(exc)) from None
        return overrides

    def build(self) -> BogieParams:
        return presets.get(self.preset).replace(**self.overrides)


Disturbance = Annotated[
    dict[StateName, Annotated[float, Field(ge=-1.0, le=1.0)]],
    Field(description="initial state components (the rest zero) [m, rad, m/s, rad/s]"),
]


class _Integration(_Strict):
    method: Method = "DOP853"
    rtol: Tolerance = 1e-8
    atol: Tolerance = 1e-12


class SweepJobCreate(_Integration):
    """A speed sweep: the resultant bifurcation diagram (``bogie sweep``)."""

    kind: Literal["sweep"]
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    v_start: Speed
    v_end: Speed
    dv: float = Field(description="speed step [m/s], with the sign of v_end - v_start")
    direction: Literal["up", "down", "both"] = "up"
    transient: Seconds = 3.0
    record: Annotated[float, Field(gt=0, le=1e5, description="recorded time per speed [s]")] = 5.0
    warm_start: bool = True
    keep: list[StateName] = Field(["yt", "yw1"], min_length=1,
                                  max_length=14)  # fmt: skip
    disturbance: Disturbance = Field({"yw1": 1e-3})
    warmup: int = Field(3, ge=0, le=50, description="speeds a parallel chunk runs early")
    classify: dict[str, float] = Field(
        default_factory=dict,
        description="classification thresholds: "
        + ", ".join(f"{f.name} (default {f.default})" for f in fields(ClassifyOptions)),
    )
    refine: float | None = Field(
        None,
        description="then locate every change of the classification to this width [m/s] by "
        "bisection (its records come after the grid's, marked refined)",
    )

    @field_validator("dv")
    @classmethod
    def _step(cls, dv: float, info: ValidationInfo) -> float:
        start, end = info.data.get("v_start"), info.data.get("v_end")
        if dv == 0:
            raise ValueError("dv must be non-zero")
        if start is not None and end is not None and end != start and (end - start) * dv < 0:
            raise ValueError(f"dv must have the sign of v_end - v_start = {end - start:g}")
        return dv

    @field_validator("refine")
    @classmethod
    def _refine(cls, width: float | None, info: ValidationInfo) -> float | None:
        start, end = info.data.get("v_start"), info.data.get("v_end")
        if width is not None and start is not None and end is not None:
            try:
                refinement_width([start, end], width)
            except BogieError as exc:
                raise ValueError(str(exc)) from None
        return width

    @field_validator("classify")
    @classmethod
    def _classify(cls, values: dict[str, float]) -> dict[str, float]:
        try:
            ClassifyOptions.from_values(values)
        except BogieError as exc:
            raise ValueError(str(exc)) from None
        return values

    def speeds(self) -> int:
        return int(speed_grid(self.v_start, self.v_end, self.dv).size)

    def units(self) -> int:
        return self.speeds() * (2 if self.direction == "both" else 1)

    def simulated_seconds(self) -> float:
        return self.units() * (self.transient + self.record)

    def classify_options(self) -> ClassifyOptions:
        return ClassifyOptions.from_values(self.classify)


class ContinuationJobCreate(_Strict):
    """The Hopf point, the root locus, and the tree of periodic branches from the Hopf point
    (``bogie continue --from-hopf``)."""

    kind: Literal["continuation"]
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    v_min: Speed = 40.0
    v_max: Speed = 140.0
    max_points: int = Field(600, ge=2, description="most points of the periodic branches, in all")
    amplitude: float = Field(3e-4, gt=0, lt=5e-3, description="first cycle's size [m]")
    switch: Switch = Field(
        "all",
        description="start new branches at symmetry-breaking points D (the two mirror-image "
        "asymmetric branches), at period doublings PD (the doubled branch), at both, or none",
    )
    locus_step: float = Field(
        1.0, gt=0, le=100, description="speed step of the root locus of the zero solution [m/s]"
    )

    @field_validator("v_max")
    @classmethod
    def _range(cls, v_max: float, info: ValidationInfo) -> float:
        v_min = info.data.get("v_min")
        if v_min is not None and v_max <= v_min:
            raise ValueError(f"v_max must be > v_min = {v_min}")
        return v_max

    def locus_points(self) -> int:
        return int(speed_grid(self.v_min, self.v_max, self.locus_step).size)

    def units(self) -> int:
        # The Hopf point, the root locus and the points of the branches (at most).
        return 1 + self.locus_points() + self.max_points

    def simulated_seconds(self) -> float:
        return 0.0


class AnalysisJobCreate(_Integration):
    """Phase portrait, Poincaré maps, spectrum (and Lyapunov exponents) at one speed
    (``bogie analyze``)."""

    kind: Literal["analysis"]
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    speed: Speed
    transient: Seconds = 20.0
    record: Annotated[float, Field(gt=0, le=1e5, description="analysed time [s]")] = 20.0
    disturbance: Disturbance = Field({"yw1": 0.012})
    sample_rate: float = Field(1000.0, ge=1.0, le=1e5, description="samples per second [Hz]")
    components: list[StateName] = Field(
        ["yt", "yw1", "dyw1", "pst"], min_length=1, max_length=14, description="sampled"
    )
    spectrum_component: StateName = "yt"
    spectrum_method: Literal["welch", "periodogram"] = "welch"
    lyapunov: int = Field(0, ge=0, le=14, description="number of Lyapunov exponents")
    interval: float = Field(0.5, gt=0, le=100, description="re-orthonormalisation interval [s]")
    check: bool = Field(False, description="also the largest exponent from two trajectories")

    def units(self) -> int:
        return 1

    def simulated_seconds(self) -> float:
        # The Lyapunov exponents integrate the recording again with k tangent vectors.
        return self.transient + self.record * (1 + self.lyapunov + 2 * self.check)

    def samples(self) -> float:
        return self.record * self.sample_rate * len(self.components)


class LyapunovJobCreate(_Integration):
    """The k largest Lyapunov exponents at one speed, with their running estimates."""

    kind: Literal["lyapunov"]
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    speed: Speed
    count: int = Field(3, ge=1, le=14, description="number of exponents")
    transient: Seconds = 20.0
    duration: Annotated[float, Field(gt=0, le=1e5, description="averaging time [s]")] = 100.0
    interval: float = Field(0.5, gt=0, le=100, description="re-orthonormalisation interval [s]")
    disturbance: Disturbance = Field({"yw1": 0.012})
    check: bool = Field(False, description="also the largest exponent from two trajectories")

    def units(self) -> int:
        return 1

    def simulated_seconds(self) -> float:
        return self.transient + self.duration * (1 + self.count + 2 * self.check)


class UnknownSpec(_Strict):
    """A parameter to fit, within bounds (units of the spec); ``scale``: log, linear or auto
    (log where the bounds span a decade). Checked by the core (bogie.studies.calibrate)."""

    name: str
    low: float
    high: float
    scale: Literal["auto", "log", "linear"] = "auto"

    @model_validator(mode="after")
    def _core_rules(self) -> UnknownSpec:
        _core(Unknown, **self.model_dump())
        return self


class TargetSpec(_Strict):
    """A bifurcation value to reproduce (bogie.studies.calibrate.QUANTITIES; hopf_type and
    branch_point_kind take a name), its weight, and for base_frequency the speed [m/s]."""

    quantity: Quantity
    value: float | str
    weight: float = Field(1.0, gt=0, le=1e9)
    speed: Speed | None = None

    @model_validator(mode="after")
    def _core_rules(self) -> TargetSpec:
        _core(Target, **self.model_dump())
        return self


def _core(build: Callable[..., Any], *args: Any, **fields: Any) -> Any:
    """The core's object, its InputError as a validation error (the rules live there)."""
    try:
        return build(*args, **fields)
    except BogieError as exc:
        raise ValueError(str(exc)) from None


class CalibrationJobCreate(_Strict):
    """Unknown parameters fitted to published or measured bifurcation values (``bogie
    calibrate``; the body is its --spec file with ``"kind": "calibration"``)."""

    kind: Literal["calibration"]
    params: ParamsSpec = Field(default_factory=ParamsSpec)
    unknowns: list[UnknownSpec] = Field(min_length=1, max_length=40)
    targets: list[TargetSpec] = Field(min_length=1, max_length=40)
    prior: float = Field(0.0, ge=0, le=1e6, description="weight of the pull toward the base")
    v_min: Speed = 40.0
    v_max: Speed = 140.0
    max_evaluations: int = Field(200, ge=2, le=10_000, description="the optimiser's budget")
    tolerance: float = Field(1e-10, gt=0, lt=1, description="the optimiser's ftol, xtol, gtol")

    @model_validator(mode="after")
    def _core_rules(self) -> CalibrationJobCreate:
        _core(Request.from_dict, self.request_data())
        return self

    def request_data(self) -> dict[str, Any]:
        return self.model_dump(mode="json", exclude={"kind"})

    def request(self) -> Request:
        return Request.from_dict(self.request_data())

    def units(self) -> int:
        # The optimiser's evaluations, the central differences at the answer, the result.
        return self.max_evaluations + 2 * len(self.unknowns) + 1

    def simulated_seconds(self) -> float:
        return 0.0


JobSpec = (
    SweepJobCreate
    | ContinuationJobCreate
    | AnalysisJobCreate
    | LyapunovJobCreate
    | CalibrationJobCreate
)
JobCreate = Annotated[JobSpec, Field(discriminator="kind")]
KINDS = ("sweep", "continuation", "analysis", "lyapunov", "calibration")
_MODELS: dict[str, type[BaseModel]] = {
    "sweep": SweepJobCreate,
    "continuation": ContinuationJobCreate,
    "analysis": AnalysisJobCreate,
    "lyapunov": LyapunovJobCreate,
    "calibration": CalibrationJobCreate,
}


def parse_spec(data: dict[str, Any]) -> JobSpec:
    """A stored spec (``model_dump(mode="json")``) back as its model."""
    return _MODELS[data["kind"]].model_validate(data)  # type: ignore[return-value]


def limit_errors(spec: JobSpec, settings: Settings) -> list[dict[str, Any]]:
    """Errors (FastAPI's format) for a spec exceeding the server's limits; empty when within."""
    errors: list[dict[str, Any]] = []

    def error(field: str, message: str, value: Any) -> None:
        errors.append({"loc": ("body", field), "msg": message, "type": "value_error",
                       "input": value})  # fmt: skip

    def grid_within(field: str, what: str, count: Callable[[], int], value: float) -> bool:
        """Whether a speed grid can be built and is short enough (else the error is added)."""
        try:
            speeds = count()
        except BogieError as exc:  # e.g. a step below the float resolution
            error(field, str(exc), value)
            return False
        if speeds > settings.max_speeds:
            error(field, f"{what} has {speeds} speeds; at most {settings.max_speeds} allowed "
                  "(BOGIE_MAX_SPEEDS)", value)  # fmt: skip
            return False
        return True

    if isinstance(spec, SweepJobCreate) and not grid_within("dv", "the sweep", spec.speeds,
                                                            spec.dv):  # fmt: skip
        return errors
    if isinstance(spec, ContinuationJobCreate):
        if spec.max_points > settings.max_points:
            error("max_points", f"at most {settings.max_points} points allowed "
                  "(BOGIE_MAX_POINTS)", spec.max_points)  # fmt: skip
        if not grid_within("locus_step", "the root locus", spec.locus_points, spec.locus_step):
            return errors
    if isinstance(spec, AnalysisJobCreate) and spec.samples() > settings.max_samples:
        error("sample_rate", f"record * sample_rate * components = {spec.samples():.0f} "
              f"values; at most {settings.max_samples} allowed (BOGIE_MAX_SAMPLES)",
              spec.sample_rate)  # fmt: skip
    seconds = spec.simulated_seconds()
    if not errors and seconds > settings.max_simulated_seconds:
        field = "record" if isinstance(spec, SweepJobCreate | AnalysisJobCreate) else "duration"
        error(field, f"the job integrates {seconds:.0f} s of motion; at most "
              f"{settings.max_simulated_seconds:.0f} s allowed (BOGIE_MAX_SIMULATED_SECONDS)",
              getattr(spec, field))  # fmt: skip
    return errors


def initial_state(disturbance: Mapping[StateName, float]) -> list[float]:
    """The full state vector [m, rad, m/s, rad/s] of a disturbance given by components."""
    return [float(v) for v in state(**{str(k): v for k, v in disturbance.items()})]
