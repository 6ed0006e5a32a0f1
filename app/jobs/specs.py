"""What a client may ask for: one job kind per registered study (``bogie.studies.registry``),
its request model the study's options with ``"kind": name``, all in one discriminated union.

Field ranges are checked by the options models (the core's); the limits that depend on the
server's settings (number of speeds, integrated time, continuation points, samples) by
:func:`limit_errors` from the study's cost estimate, before any work starts. Both report errors
in FastAPI's 422 format, with the field's location and the allowed range.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, Field, create_model, field_validator

from app.settings import Settings
from bogie.studies import registry
from bogie.studies.registry import VALUE_BYTES, Cost, Study

Resolve = Callable[[Any], Any]  # a request's ``params`` (as sent) -> as the core reads them


def _job_model(study: Study, resolve: Resolve | None = None) -> type[BaseModel]:
    title = "".join(part.title() for part in study.name.split("_"))
    kind: Any = Literal[study.name]
    validators: dict[str, Any] = {}
    if resolve is not None and "params" in study.options.model_fields:
        # Before the core reads them: a user preset's name becomes its values.
        validators["resolve_presets"] = field_validator("params", mode="before")(
            lambda cls, params: resolve(params)
        )
    return create_model(
        f"{title}JobCreate",
        __base__=study.options,
        __doc__=study.description,
        __validators__=validators,
        kind=(kind, ...),
    )


def job_models(resolve: Resolve | None = None) -> dict[str, type[BaseModel]]:
    """The request model of every job kind, by kind (``resolve``: see :func:`job_create`)."""
    return {name: _job_model(study, resolve) for name, study in registry.studies().items()}


def kinds() -> tuple[str, ...]:
    return tuple(registry.studies())


def job_create(resolve: Resolve | None = None) -> Any:
    """The request body: the union of the job models, told apart by ``kind``; their
    ``params`` go through ``resolve`` first (the service's user presets) when given."""
    models = tuple(job_models(resolve).values())
    return Annotated[Union[models], Field(discriminator="kind")]  # noqa: UP007


def study_of(spec: BaseModel) -> Study:
    return registry.get(spec.kind)  # type: ignore[attr-defined]


def options_of(spec: BaseModel) -> Any:
    """The study's options of a validated request: its fields as validated (no second
    validation), in the study's own model, which the worker processes can unpickle (the
    request models are made at run time)."""
    options = study_of(spec).options
    values = {name: getattr(spec, name) for name in options.model_fields}
    return options.model_construct(_fields_set=set(spec.model_fields_set) & set(values), **values)


def parse_spec(data: dict[str, Any]) -> Any:
    """A stored spec (``model_dump(mode="json")``) back as the study's options."""
    return registry.get(data["kind"]).parse({k: v for k, v in data.items() if k != "kind"})


def limit_errors(spec: BaseModel, cost: Cost, settings: Settings) -> list[dict[str, Any]]:
    """Errors (FastAPI's format) for a spec whose ``cost`` (its study's estimate) exceeds the
    server's limits; empty when within."""
    errors: list[dict[str, Any]] = []

    def error(field: str, message: str) -> None:
        errors.append(
            {
                "loc": ("body", field),
                "msg": message,
                "type": "value_error",
                "input": getattr(spec, field, None),
            }
        )

    for field, (what, speeds) in cost.grids.items():
        if speeds > settings.max_speeds:
            error(
                field,
                f"{what} has {speeds} speeds; at most {settings.max_speeds} allowed "
                "(BOGIE_MAX_SPEEDS)",
            )
    if cost.points > settings.max_points:
        error("max_points", f"at most {settings.max_points} points allowed (BOGIE_MAX_POINTS)")
    if cost.samples > settings.max_samples:
        error(
            cost.samples_field,
            f"the job would store about {cost.samples:.0f} values "
            f"({cost.samples * VALUE_BYTES / 1e6:.0f} MB); at most {settings.max_samples} "
            f"allowed (BOGIE_MAX_SAMPLES): change {cost.samples_options}",
        )
    if not errors and cost.cpu_seconds > settings.max_cpu_seconds:
        error(
            cost.seconds_field,
            f"the job would take about {cost.cpu_seconds:.0f} s of CPU "
            f"(the study's cost model); at most {settings.max_cpu_seconds:.0f} s allowed "
            "(BOGIE_MAX_CPU_SECONDS)",
        )
    if not errors and cost.simulated_seconds > settings.max_simulated_seconds:
        error(
            cost.seconds_field,
            f"the job integrates {cost.simulated_seconds:.0f} s of "
            f"motion; at most {settings.max_simulated_seconds:.0f} s allowed "
            "(BOGIE_MAX_SIMULATED_SECONDS)",
        )
    return errors
