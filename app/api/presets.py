"""``/presets``: the shipped parameter sets, with units."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel

from bogie import BogieParams, presets

router = APIRouter(prefix="/presets", tags=["presets"])


class PresetPublic(BaseModel):
    name: str
    description: str
    values: dict[str, float | bool]
    units: dict[str, str]
    descriptions: dict[str, str]
    sources: dict[str, str]  # per value: "paper", "fitted" or "spec" (bogie.model.presets)
    notes: dict[str, str]
    fit: dict[str, Any] | None


@router.get("", summary="Names of the shipped parameter presets, and the dashboard's default")
def list_presets() -> dict[str, Any]:
    return {"presets": presets.names(), "default": presets.DEFAULT}


@router.get("/{name}", summary="One preset's values with units and meanings")
def get_preset(name: str) -> PresetPublic:
    preset = presets.describe(name)  # PresetNotFoundError -> 404 in app.main
    fields: dict[str, Any] = BogieParams.model_fields
    return PresetPublic(
        name=name,
        description=preset.description,
        values=preset.params.model_dump(),
        units=BogieParams.units(),
        descriptions={key: info.description or "" for key, info in fields.items()},
        sources=preset.sources,
        notes=preset.notes,
        fit=preset.fit,
    )
