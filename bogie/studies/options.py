"""The building blocks of the studies' options models: one frozen pydantic model per study
(``bogie.studies.registry``) holds its defaults, bounds, units and help text, and the CLI,
the service and the page derive their forms from it.

``Flags`` is metadata for the command line only (old flag names kept as aliases, a parser for
a compact syntax); pydantic and the JSON schema ignore it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from bogie.dynamics.tableaux import METHODS
from bogie.errors import BogieError, InputError, ParameterError
from bogie.model import presets
from bogie.model.layout import STATE_NAMES, state
from bogie.model.params import PARAMETER_NAMES, BogieParams


@dataclass(frozen=True)
class Flags:
    """How a field reads on the command line: extra (older) flag names; ``parse`` turns one
    argument into the field's value (or, with ``repeat``, into one item of its list);
    ``negative``: a flag that sets a boolean field to False."""

    aliases: tuple[str, ...] = ()
    parse: Callable[[str], Any] | None = None
    metavar: str | None = None
    repeat: bool = False
    negative: str | None = None


FORM = "x-form"  # the key of a field's layout hints in its JSON schema


def form(
    label: str,
    row: int,
    *,
    choices: Mapping[str, str] | None = None,
    start: Any = None,
    **schema: Any,
) -> dict[str, Any]:
    """A field's ``json_schema_extra`` with the hints that lay it out in its study's form on
    the dashboard (the options that have them, in declaration order): its ``label``, the
    ``row`` it shares with the fields of that number, the words for each of its ``choices``
    (in their order) and, as ``start``, the value the form starts from where it is not the
    default; ``schema``: other entries of the field's JSON schema (an ``example``)."""
    hints: dict[str, Any] = {"label": label, "row": row}
    if choices is not None:
        hints["choices"] = dict(choices)
    if start is not None:
        hints["start"] = start
    return {**schema, FORM: hints}


def parse_assignments(text: str, what: str = "item") -> dict[str, float]:
    """``"yw1=0.012,yt=0.001"`` -> ``{"yw1": 0.012, "yt": 0.001}``."""
    values: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"{what} {item!r} must look like name=value")
        try:
            values[name.strip()] = float(value)
        except ValueError as exc:
            raise InputError(f"{what} value {value!r} of {name!r} is not a number") from exc
    return values


def parse_names(text: str) -> list[str]:
    """``"yt,yw1"`` -> ``["yt", "yw1"]``."""
    return [name.strip() for name in text.split(",") if name.strip()]


# The state names of bogie.model.layout.STATE_NAMES, the one list.
StateName = Literal[STATE_NAMES]  # type: ignore[valid-type]
# The speed floor: below 1 m/s the creep forces (about 1/V) make the motion so stiff that a
# simulated second costs seconds of CPU (1.7 s at 0.001 m/s, 2.4 ms at 100 m/s).
SPEED_FLOOR = 1.0
Speed = Annotated[float, Field(ge=SPEED_FLOOR, le=1000, description="forward speed [m/s]")]
Seconds = Annotated[float, Field(ge=0, le=1e5, description="[s]")]
Tolerance = Annotated[float, Field(ge=1e-14, le=1e-3)]
Method = Literal[METHODS]  # type: ignore[valid-type]  # the Runge-Kutta pairs' table
# The Lyapunov check's two trajectories are integrated at least this tightly: their
# separation (some 1e-6 of the state) must stay well above the integration error.
CHECK_RTOL, CHECK_ATOL = 1e-11, 1e-13


def parse_state(text: str) -> dict[str, float]:
    return parse_assignments(text, "initial state item")


Disturbance = Annotated[
    dict[StateName, Annotated[float, Field(ge=-1.0, le=1.0)]],
    Flags(aliases=("--init",), parse=parse_state, metavar="NAME=VALUE,..."),
]
Components = Annotated[list[StateName], Flags(parse=parse_names, metavar="NAME,...")]


def above_v_min(v_max: float, info: ValidationInfo) -> float:
    """A speed range's rule, for the field validator of its ``v_max``: above ``v_min``."""
    v_min = info.data.get("v_min")
    if v_min is not None and v_max <= v_min:
        raise ValueError(f"v_max must be > v_min = {v_min}")
    return v_max


def initial_state(disturbance: Mapping[str, float]) -> list[float]:
    """The full state vector [m, rad, m/s, rad/s] of a disturbance given by components."""
    return [float(v) for v in state(**{str(k): v for k, v in disturbance.items()})]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class ParamsSpec(Strict):
    """The bogie's parameters: a preset plus overrides (names and units of docs/model.md).

    ``values``, when given, are the preset's values in full, so that the request does not
    depend on a preset list: the service puts a user preset's values there at submission
    (``preset`` then keeps its name), and the job stays what it was if the preset is deleted.
    Without them ``preset`` names a shipped preset; with them it names none (or they are its
    values): a name never stands for other values.
    """

    preset: str = Field(
        presets.DEFAULT, pattern=presets.NAME_PATTERN, description="preset name (GET /presets)"
    )
    values: BogieParams | None = Field(
        None, description="every parameter's value, in place of the shipped preset's"
    )
    overrides: dict[str, float] = Field(
        default_factory=dict, description="parameter values replacing the preset's"
    )

    @field_validator("overrides")
    @classmethod
    def _valid_overrides(cls, overrides: dict[str, float], info: ValidationInfo) -> dict:
        unknown = sorted(set(overrides) - set(PARAMETER_NAMES))
        if unknown:
            named = unknown if len(unknown) <= 5 else [*unknown[:5], f"and {len(unknown) - 5} more"]
            raise ValueError(f"unknown parameters {named}; known: {', '.join(PARAMETER_NAMES)}")
        if "values" not in info.data:  # invalid values: their own errors say so
            return overrides
        base = info.data["values"]
        if base is None and info.data.get("preset") in presets.names():
            base = presets.get(info.data["preset"])
        if base is not None:
            try:
                base.replace(**overrides)
            except BogieError as exc:
                raise ValueError(str(exc)) from None
        return overrides

    @model_validator(mode="after")
    def _known_preset(self) -> ParamsSpec:
        shipped = self.preset in presets.names()
        if self.values is None and not shipped:
            raise ValueError(presets.unknown_message(self.preset))
        if self.values is not None and shipped and self.values != presets.get(self.preset):
            raise ValueError(
                f"values are not those of the shipped preset {self.preset!r}: "
                "give them another name, or give overrides"
            )
        return self

    @model_serializer(mode="wrap")
    def _without_absent_values(self, serialize: SerializerFunctionWrapHandler) -> dict:
        """As before ``values`` existed when they are not given (stored specs, documents)."""
        data: dict = serialize(self)
        if data.get("values") is None:
            data.pop("values", None)
        return data

    def build(self) -> BogieParams:
        return (self.values or presets.get(self.preset)).replace(**self.overrides)


@dataclass(frozen=True)
class ParameterFile:
    """A parameter file read into ParamsSpec's fields (:func:`read_parameter_file`): ``params``
    (not validated: ParamsSpec reads them), which of its fields holds the file's values
    (``field``: "overrides" or "values"), where the file holds them (``prefix``: "" in an
    object of values, "values." in a parameter set) and their names, so that an error of
    ParamsSpec can name the field as the file has it."""

    params: dict[str, Any]
    field: str
    prefix: str
    names: frozenset[str]

    def located(self, loc: Sequence[str | int]) -> str | None:
        """Where in the file the error of ParamsSpec at ``loc`` (its location in ParamsSpec,
        "params" left out) is: "values.kpy", "kpy", "name", "" (the file's values as a
        whole); None where the file is not the cause."""
        where = [str(part) for part in loc]
        if where == ["preset"] and self.field == "values":
            return "name"
        if where[:1] != [self.field]:
            return None
        if len(where) == 1:
            return ""
        mine = self.field == "values" or where[1] in self.names  # (overrides merge with others)
        return self.prefix + ".".join(where[1:]) if mine else None

    def value_errors(self) -> list[dict[str, Any]]:
        """What BogieParams finds wrong with the values in ``field`` (over those they replace),
        as pydantic's errors, one per field, located in ParamsSpec (``("values", "mw")``):
        where ParamsSpec says so of them as a whole (an override's range, a value set's)."""
        values = self.params.get(self.field) or {}
        try:
            if self.field == "values":
                BogieParams(**values)
            else:
                given, name = self.params.get("values"), self.params.get("preset")
                base = BogieParams(**given) if given else presets.get(name or presets.DEFAULT)
                base.replace(**values)
        except ParameterError as exc:
            if isinstance(exc.__cause__, ValidationError):
                return [{**e, "loc": (self.field, *e["loc"])} for e in exc.__cause__.errors()]
        except (BogieError, KeyError, TypeError):
            pass  # (no base to put them on: ParamsSpec's own errors say why)
        return []


def read_parameter_file(
    document: Any, params: Mapping[str, Any] | None = None, *, preset_given: bool = False
) -> ParameterFile:
    """``params`` (ParamsSpec's fields given so far, e.g. by a request file) with the values
    of a parameter file in place. Two shapes are read:

    - an object of parameter values, some or all: they replace the preset's (``overrides``);
    - a parameter set, an object with a ``values`` object: the dashboard editor's "Export
      JSON" (``{"name", "description", "values"}``, the body of ``POST /presets``), the
      service's ``GET /presets/NAME`` answer, a shipped preset's file. Its values replace the
      preset's, as the editor reads such a file; where no preset was chosen (``preset_given``
      false) its ``name`` chooses it: a shipped preset's name is that preset with the values
      that differ from it as overrides (the request the page sends after those edits), any
      other name a user preset's, its values in ``values`` (as the service puts a user
      preset's values into a job). Without a name the values are overrides.

    ParamsSpec validates the result: what is wrong with a value is said there, located by
    :meth:`ParameterFile.located`. InputError for a file of neither shape."""
    given = dict(params or {})
    if not isinstance(document, dict):
        raise InputError(
            "must hold a JSON object: parameter values by name, or a parameter set "
            '{"name", "description", "values"} (the editor\'s Export JSON)'
        )
    overrides = given.get("overrides") or {}
    if not isinstance(overrides, Mapping):
        raise InputError(f"the overrides it adds to are no object: {overrides!r:.80}")
    if "values" not in document:  # (no parameter is named "values")
        given["overrides"] = {**overrides, **document}
        return ParameterFile(given, "overrides", "", frozenset(document))
    values, name = document["values"], document.get("name")
    if not isinstance(values, dict):
        raise InputError(f"values: must be an object of parameter values; got {values!r:.80}")
    if name is not None and not isinstance(name, str):
        raise InputError(f"name: must be a preset's name; got {name!r:.80}")
    names = frozenset(values)
    if preset_given or name is None:
        given["overrides"] = {**overrides, **values}
        return ParameterFile(given, "overrides", "values.", names)
    if name in presets.names():
        shipped = presets.get(name).model_dump()
        changed = {k: v for k, v in values.items() if k not in shipped or v != shipped[k]}
        given.update(preset=name, overrides={**overrides, **changed})
        given.pop("values", None)
        return ParameterFile(given, "overrides", "values.", names)
    given.update(preset=name, values=values)
    return ParameterFile(given, "values", "values.", names)


class StudyOptions(Strict):
    """The options every study takes: the bogie's parameters."""

    params: ParamsSpec = Field(default_factory=ParamsSpec, description="the bogie")


class Integration(StudyOptions):
    """And the integrator's settings, for the studies that simulate."""

    method: Method = Field("DOP853", description="Runge-Kutta pair")
    rtol: Tolerance = Field(1e-8, description="relative tolerance")
    atol: Tolerance = Field(1e-12, description="absolute tolerance")

    def integrator(self) -> dict[str, Any]:
        """The integrator's settings as the engine's functions take them (keywords)."""
        return {"method": self.method, "rtol": self.rtol, "atol": self.atol}


def error_text(error: Mapping[str, Any]) -> str:
    """One error of a pydantic ValidationError in the words of the rule that raised it
    (without pydantic's "Value error, " before a validator's own message)."""
    return str(error["msg"]).removeprefix("Value error, ")


Options = TypeVar("Options", bound=BaseModel)


def build_options(model: type[Options], /, **fields: Any) -> Options:
    """The options ``model`` from a Python call's keywords, the omitted ones its defaults (the
    keyword forms of the core, such as ``bogie.simulate``, take no defaults of their own); a
    bad value is an InputError naming its field, as the command line's names its flag."""
    try:
        return model(**fields)
    except ValidationError as exc:
        said = []
        for error in exc.errors():
            where = ".".join(str(part) for part in error["loc"])
            given = error.get("input")
            shown = error["type"] not in ("missing", "extra_forbidden")
            got = f"; got {given!r}" if shown and not isinstance(given, dict | list) else ""
            said.append(f"{where + ': ' if where else ''}{error_text(error)}{got}")
        raise InputError("; ".join(said)) from exc


def core_rule(build: Callable[..., Any], *args: Any, **fields: Any) -> Any:
    """The core's object, its BogieError as a validation error (the rules live there)."""
    try:
        return build(*args, **fields)
    except BogieError as exc:
        raise ValueError(str(exc)) from None
