"""``/presets``: the shipped parameter sets, with units."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel

from bogie import BogieParams, presets

router = APIRouter(prefix="/presets", tags=["presets"])


class PresetPublic(BaseModel):
    name: str
    values: dict[str, float]
    units: dict[str, str]
    descriptions: dict[str, str]


@router.get("", summary="Names of the shipped parameter presets")
def list_presets() -> dict[str, list[str]]:
    return {"presets": presets.names()}


@router.get("/{name}", summary="One preset's values with units and meanings")
def get_preset(name: str) -> PresetPublic:
    params = presets.get(name)  # PresetNotFoundError -> 404 in app.main
    fields: dict[str, Any] = BogieParams.model_fields
    return PresetPublic(
        name=name,
        values=params.model_dump(),
        units=BogieParams.units(),
        descriptions={key: info.description or "" for key, info in fields.items()},
    )
