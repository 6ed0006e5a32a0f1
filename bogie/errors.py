"""The one error tree of bogie-lab.

Misuse raises; numerical failure is data (a result with a failing ``status``).

    BogieError                  base of everything this package raises on purpose
    ├── ParameterError          a model parameter is missing, unknown or out of range
    ├── InputError              a call was given a bad argument (shape, sign, finiteness)
    ├── PresetNotFoundError     no preset of that name
    ├── IntegrationError        raised only where a caller asked for failures to raise
    └── ConvergenceError        an iterative solver (Newton, continuation) did not converge

``ParameterError``, ``InputError`` and ``PresetNotFoundError`` are also ``ValueError`` so that
generic code catching ``ValueError`` still sees them.
"""

from __future__ import annotations


class BogieError(Exception):
    """Base class of every error bogie-lab raises on purpose."""


class ParameterError(BogieError, ValueError):
    """A model parameter is missing, unknown or outside its allowed range."""


class InputError(BogieError, ValueError):
    """An argument of a call is malformed: wrong shape, non-finite, wrong sign."""


class PresetNotFoundError(BogieError, KeyError):
    """No preset with the requested name exists."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else ""


class IntegrationError(BogieError):
    """The integrator failed and the caller asked for an exception instead of a status."""


class ConvergenceError(BogieError):
    """An iterative solver did not converge."""
