"""Embedded explicit Runge-Kutta pairs with dense output, as data.

A pair has ``s`` main stages (``A``, ``b``, ``c``); the solution is ``y1 = y0 + h * b @ K[:s]`` and
stage ``s`` is ``f(y1)``, reused as the first stage of the next step (FSAL). The error estimate is
``h * E @ K[:s + 1]`` (one row: plain estimate; two rows: Hairer's DOP853 combination of a 5th-
and a 3rd-order estimate). Dense output adds ``A_extra``/``c_extra`` stages and forms

    y(t0 + theta h) = y0 + theta (F0 + (1 - theta) (F1 + theta (F2 + (1 - theta) (F3 + ...))))

with ``F0 = y1 - y0``, ``F1 = h f0 - F0``, ``F2 = 2 F0 - h (f0 + f1)`` and
``F[3:] = h * D @ K`` (Hairer, Norsett & Wanner, Solving ODEs I, sections II.5 and II.6).

``TABLEAUX`` is the one table of pairs: the integrator's methods (:data:`METHODS`, ``PAIRS``
with the aliases) and the compiled kernels and their dispatch (generated from it by
:mod:`bogie.dynamics.kernel_source`) all derive from it. Adding a pair is adding its tableau
there and regenerating the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bogie.dynamics import dop853_coefficients as coefficients_853


@dataclass(frozen=True)
class RungeKuttaPair:
    """Coefficients and step-size control constants of one embedded pair."""

    name: str
    order: int  # order of the propagated solution
    error_order: int  # order q of the error estimate; step factor ~ err^(-1/(q+1))
    A: NDArray[np.float64]  # (s, s)
    b: NDArray[np.float64]  # (s,)
    c: NDArray[np.float64]  # (s,)
    E: NDArray[np.float64]  # (1 or 2, s + 1)
    A_extra: NDArray[np.float64]  # (n_extra, s + 1 + n_extra)
    c_extra: NDArray[np.float64]  # (n_extra,)
    D: NDArray[np.float64]  # (m, s + 1 + n_extra)
    dense_order: int
    beta: float  # PI step-control exponent (Lund stabilisation), 0 for a plain controller
    fac_min: float  # the step shrinks by at most this factor
    fac_max: float  # and grows by at most this one
    safety: float = 0.9
    aliases: tuple[str, ...] = ()  # further names that select the pair in ``integrate``

    @property
    def stages(self) -> int:
        return int(self.b.size)

    @property
    def kernel_prefix(self) -> str:
        """Prefix of the pair's generated kernels: ``dop853`` -> ``dop853_stages``, ..."""
        prefix = self.name.lower()
        if not prefix.isidentifier():
            raise ValueError(f"pair name {self.name!r} does not make a kernel name")
        return prefix


def _dopri5() -> RungeKuttaPair:
    A = np.zeros((6, 6))
    A[1, :1] = [1 / 5]
    A[2, :2] = [3 / 40, 9 / 40]
    A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
    A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    b = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
    c = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
    # b - b_hat over the 7 stages (the last is f(y1)).
    E = np.array([[71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40]])
    # Hairer's DOPRI5 dense output coefficients d1..d7 (4th-order continuous extension).
    D = np.array(
        [
            [
                -12715105075 / 11282082432,
                0.0,
                87487479700 / 32700410799,
                -10690763975 / 1880347072,
                701980252875 / 199316789632,
                -1453857185 / 822651844,
                69997945 / 29380423,
            ]
        ]
    )
    return RungeKuttaPair(
        name="DOP5",
        order=5,
        error_order=4,
        A=A,
        b=b,
        c=c,
        E=E,
        A_extra=np.zeros((0, 7)),
        c_extra=np.zeros(0),
        D=D,
        dense_order=4,
        beta=0.04,
        fac_min=0.2,
        fac_max=10.0,
        aliases=("DOPRI5", "RK45"),
    )


def _dop853() -> RungeKuttaPair:
    s = coefficients_853.N_STAGES
    return RungeKuttaPair(
        name="DOP853",
        order=8,
        error_order=7,
        A=np.ascontiguousarray(coefficients_853.A[:s, :s]),
        b=np.ascontiguousarray(coefficients_853.B),
        c=np.ascontiguousarray(coefficients_853.C[:s]),
        E=np.ascontiguousarray(np.vstack([coefficients_853.E5, coefficients_853.E3])),
        A_extra=np.ascontiguousarray(coefficients_853.A[s + 1 :, :]),
        c_extra=np.ascontiguousarray(coefficients_853.C[s + 1 :]),
        D=np.ascontiguousarray(coefficients_853.D),
        dense_order=7,
        beta=0.0,
        fac_min=0.333,
        fac_max=6.0,
    )


DOP5 = _dopri5()
DOP853 = _dop853()

# The pairs, in the order of their method ids in the compiled dispatch.
TABLEAUX: tuple[RungeKuttaPair, ...] = (DOP5, DOP853)

METHODS: tuple[str, ...] = tuple(pair.name for pair in TABLEAUX)

# Every name that selects a pair (upper case): its own and its aliases.
PAIRS: dict[str, RungeKuttaPair] = {
    name.upper(): pair for pair in TABLEAUX for name in (pair.name, *pair.aliases)
}
