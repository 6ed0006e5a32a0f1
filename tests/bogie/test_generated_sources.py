"""Generated sources are current: each committed file equals what its generator writes now."""

from __future__ import annotations

import re
from pathlib import Path

from bogie.dynamics import kernel_source, rk_kernels
from bogie.model import derivatives, equations, layout, parameter_index


def test_runge_kutta_kernels_are_current() -> None:
    # rk_kernels.py is written out from the tables; a changed table must be regenerated.
    assert Path(rk_kernels.__file__).read_text(encoding="utf-8") == kernel_source.module_source()


def test_parameter_index_is_current() -> None:
    # parameter_index.py is written out from VECTOR_LAYOUT; a changed layout must be regenerated.
    text = Path(parameter_index.__file__).read_text(encoding="utf-8")
    assert text == layout.parameter_index_source()
    for position, name in enumerate(layout.VECTOR_LAYOUT):
        assert getattr(parameter_index, name) == position
    assert parameter_index.SIZE == len(layout.VECTOR_LAYOUT)


def test_kernels_read_parameters_by_name() -> None:
    for module in (equations, derivatives):
        source = Path(module.__file__ or "").read_text(encoding="utf-8")
        assert not re.findall(r"\bp\[\s*\d", source), module.__name__
