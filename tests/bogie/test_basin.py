"""Basin images of the bogie: the image of a symmetric bogie is its own mirror image, small
disturbances die out and large ones hunt between C and A, the image is the same on one
process or two and after a resume, and bad input is named."""

from __future__ import annotations

from contextlib import closing
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from bogie.cli import main
from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.studies import registry
from bogie.studies.basin import BasinOptions

GRID = {"speed": 80.0, "resolution": 12}


def options(**given: Any) -> BasinOptions:
    return BasinOptions.model_validate({**GRID, **given})


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    with closing(ProcessExecutor(2)) as pool:
        return list(registry.get("basin").run(options(), pool))


def test_the_image_of_a_symmetric_bogie_is_its_own_mirror_image(
    records: list[dict[str, Any]],
) -> None:
    """At 80 m/s (between C and A on gao2012) the grid over yw1 and yt from -12 to 12 mm holds
    two attractors: rest, whose basin holds the smallest disturbances, and the symmetric
    cycles, whose basin holds the largest. R maps a start (yw1, yt) to (-yw1, -yt) and its
    motion to the mirror image: the cell there falls on the same attractor."""
    document = registry.get("basin").document(options(), records)
    labels = {a["name"]: a["label"] for a in document["attractors"]}
    assert sorted(labels.values()) == ["periodic 1/1, symmetric", "stationary"]
    cells = np.array(document["cells"], dtype=object)
    assert cells.shape == (12, 12) and not np.any(cells == None)  # noqa: E711
    assert np.array_equal(cells, cells[::-1, ::-1])
    values = np.array(document["x"]["values"])
    centre = int(np.argmin(np.abs(values)))
    assert labels[cells[centre, centre]] == "stationary"
    assert {labels[cells[0, 0]], labels[cells[-1, -1]]} == {"periodic 1/1, symmetric"}
    assert sum(document["fractions"].values()) + document["unresolved"] == pytest.approx(1.0)


def test_the_image_is_the_same_on_one_process_or_two_and_after_a_resume(
    records: list[dict[str, Any]],
) -> None:
    study = registry.get("basin")
    assert list(study.run(options(), SerialExecutor())) == records
    rows = [k for k, r in enumerate(records) if r["type"] == "basin_row"]
    cut = rows[4] + 1  # (five rows stored, the attractors they met among them)
    assert list(study.run(options(), SerialExecutor(), records[:cut])) == records[cut:]


@pytest.mark.parametrize(
    ("given", "named"),
    [
        ({"x": "yt"}, "two components"),
        ({"base": {"yw1": 0.001}}, "an axis of the grid"),
        ({"x_from": 0.01, "x_to": 0.01}, "x_from and x_to must differ"),
        ({"resolution": 1}, "resolution"),
        ({"y": "yw9"}, "yw9"),
    ],
)
def test_bad_input_is_refused_naming_it(given: dict[str, Any], named: str) -> None:
    with pytest.raises(ValidationError, match=named):
        options(**given)


def test_the_command_line_refuses_bad_input_with_exit_status_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["basin", "--speed", "80", "--x", "yt", "--quiet"]) == 2
    assert "two components" in capsys.readouterr().err
