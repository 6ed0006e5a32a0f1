"""Named parameter sets shipped as JSON files in ``bogie/model/presets/``.

``reference`` holds the values of ``shared/spec/model.md`` section 7 (paper values where printed,
the spec's starting values elsewhere; ``k0`` as printed in the paper, 14.6e7 N/m).
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

from bogie.errors import PresetNotFoundError
from bogie.model.params import BogieParams

_PACKAGE = "bogie.model"


def _preset_files() -> dict[str, resources.abc.Traversable]:
    folder = resources.files(_PACKAGE) / "presets"
    return {
        entry.name.removesuffix(".json"): entry
        for entry in folder.iterdir()
        if entry.name.endswith(".json")
    }


def names() -> list[str]:
    """Names of the shipped presets, sorted."""
    return sorted(_preset_files())


@cache
def get(name: str) -> BogieParams:
    """The preset called ``name`` as validated :class:`BogieParams`."""
    files = _preset_files()
    if name not in files:
        raise PresetNotFoundError(f"unknown preset {name!r}; available: {', '.join(names())}")
    return BogieParams(**json.loads(files[name].read_text(encoding="utf-8")))
