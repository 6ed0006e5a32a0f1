"""Equilibria of any system and their stability along a parameter: Newton's method, the
eigenvalues of the Jacobian, the critical pair followed continuously (root locus data), and the
Hopf point where that pair crosses the imaginary axis.

Generic: a :class:`System` with a Jacobian and a flat parameter vector of which one entry (the
``parameter_index``) is varied, as in the sweeps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.system import System
from bogie.errors import ConvergenceError, InputError


def _vector(base: NDArray[np.float64], index: int, value: float) -> NDArray[np.float64]:
    vector = base.copy()
    vector[index] = value
    return vector


def find_equilibrium(
    system: System,
    p: ArrayLike,
    guess: ArrayLike,
    *,
    tol: float = 1e-12,
    max_iterations: int = 50,
) -> NDArray[np.float64]:
    """An equilibrium ``f(x, p) = 0`` by Newton's method from ``guess`` (the system's
    Jacobian); converged when ``|f|_inf <= tol (1 + |x|_inf)`` scaled by the first residual.
    Raises :class:`ConvergenceError` otherwise."""
    if system.jacobian is None:
        raise InputError(f"system {system.name!r} provides no Jacobian")
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    x = np.array(guess, dtype=np.float64)
    residual = system.evaluate(x, parameters)
    scale = max(1.0, float(np.abs(residual).max()))
    for _ in range(max_iterations):
        if float(np.abs(residual).max()) <= tol * scale:
            return x
        step = np.linalg.solve(system.evaluate_jacobian(x, parameters), -residual)
        x = x + step
        residual = system.evaluate(x, parameters)
        if not np.all(np.isfinite(residual)):
            break
    raise ConvergenceError(
        f"Newton's method found no equilibrium of {system.name!r} from the guess: residual "
        f"{float(np.abs(residual).max()):.3g} after {max_iterations} iterations"
    )


@dataclass(frozen=True)
class EquilibriumPoint:
    """An equilibrium at one parameter value with its spectrum.

    ``critical`` is the eigenvalue of the followed critical pair (Im >= 0), matched to the
    previous point by continuity; ``rightmost`` the eigenvalue of largest real part.
    """

    value: float
    state: NDArray[np.float64]
    eigenvalues: NDArray[np.complex128]
    critical: complex
    rightmost: complex
    stable: bool

    def as_dict(self) -> dict[str, Any]:
        return {
            "value": self.value,
            "state": self.state.tolist(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "critical": [self.critical.real, self.critical.imag],
            "rightmost": [self.rightmost.real, self.rightmost.imag],
            "stable": self.stable,
        }


def _spectrum(system: System, x: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[Any]:
    eigenvalues = np.linalg.eigvals(system.evaluate_jacobian(x, p))
    return np.asarray(eigenvalues[np.argsort(-eigenvalues.real)], dtype=np.complex128)


def follow_equilibrium(
    system: System,
    base_vector: ArrayLike,
    parameter_index: int,
    values: Sequence[float],
    guess: ArrayLike,
    *,
    stop: Callable[[], bool] | None = None,
) -> Iterator[EquilibriumPoint]:
    """The equilibrium continued from ``guess`` over ``values`` (natural continuation: each
    Newton solve starts from the previous equilibrium), one point per value. The critical pair
    starts as the rightmost complex pair at the first value and is then followed by continuity
    (the eigenvalue nearest to the last one). ``stop()`` returning True ends the generator."""
    base = np.ascontiguousarray(base_vector, dtype=np.float64)
    if not values:
        raise InputError("values must not be empty")
    x = np.array(guess, dtype=np.float64)
    critical: complex | None = None
    for value in values:
        if stop is not None and stop():
            return
        p = _vector(base, parameter_index, float(value))
        x = find_equilibrium(system, p, x)
        eigenvalues = _spectrum(system, x, p)
        upper = eigenvalues[eigenvalues.imag >= 0]
        if critical is None:
            complex_pairs = upper[upper.imag > 0]
            critical = complex(complex_pairs[0] if complex_pairs.size else upper[0])
        else:
            critical = complex(upper[np.argmin(np.abs(upper - critical))])
        yield EquilibriumPoint(
            value=float(value),
            state=x.copy(),
            eigenvalues=eigenvalues,
            critical=critical,
            rightmost=complex(eigenvalues[0]),
            stable=bool(eigenvalues[0].real < 0),
        )


@dataclass(frozen=True)
class HopfPoint:
    """Where a complex pair of the equilibrium's Jacobian crosses the imaginary axis."""

    value: float
    eigenvalue: complex  # the pair member with Im > 0 at the Hopf point
    frequency: float  # Im of the pair [rad/s]
    crossing_speed: float  # d Re(lambda) / d value at the crossing (> 0: loses stability)
    state: NDArray[np.float64]

    @property
    def frequency_hz(self) -> float:
        return self.frequency / (2 * math.pi)

    def as_dict(self) -> dict[str, Any]:
        return {
            "value": self.value,
            "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
            "frequency": self.frequency,
            "frequency_hz": self.frequency_hz,
            "crossing_speed": self.crossing_speed,
            "direction": "stability lost" if self.crossing_speed > 0 else "stability gained",
            "state": self.state.tolist(),
        }


def locate_hopf(
    system: System,
    base_vector: ArrayLike,
    parameter_index: int,
    low: float,
    high: float,
    guess: ArrayLike,
    *,
    scan_points: int = 41,
    xtol: float = 1e-9,
) -> HopfPoint:
    """The first Hopf point of the equilibrium between ``low`` and ``high``: the rightmost
    complex pair's real part is scanned on ``scan_points`` values, the first sign change is
    refined by Brent's method to ``xtol`` in the parameter. Raises :class:`ConvergenceError`
    when no complex pair crosses in the interval."""
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise InputError(f"need finite low < high; got low={low}, high={high}")
    if scan_points < 2:
        raise InputError(f"scan_points must be >= 2; got {scan_points}")
    base = np.ascontiguousarray(base_vector, dtype=np.float64)
    state = np.array(guess, dtype=np.float64)

    def equilibrium(value: float) -> NDArray[np.float64]:
        nonlocal state
        state = find_equilibrium(system, _vector(base, parameter_index, value), state)
        return state

    def growth(value: float) -> float:
        p = _vector(base, parameter_index, value)
        eigenvalues = _spectrum(system, equilibrium(value), p)
        pairs = eigenvalues[eigenvalues.imag > 1e-9 * max(1.0, float(np.abs(eigenvalues).max()))]
        if pairs.size == 0:
            return -math.inf
        return float(pairs.real.max())

    grid = np.linspace(low, high, scan_points)
    values = [growth(v) for v in grid]
    from scipy.optimize import brentq  # (here: its import takes most of a second)

    for k in range(scan_points - 1):
        if (
            (values[k] < 0) != (values[k + 1] < 0)
            and math.isfinite(values[k])
            and math.isfinite(values[k + 1])
        ):
            root = float(
                brentq(growth, grid[k], grid[k + 1], xtol=xtol, rtol=4 * np.finfo(float).eps)
            )
            p = _vector(base, parameter_index, root)
            x = equilibrium(root)
            eigenvalues = _spectrum(system, x, p)
            pairs = eigenvalues[eigenvalues.imag > 0]
            eigenvalue = complex(pairs[np.argmax(pairs.real)])
            delta = max(1e-6 * max(1.0, abs(root)), 10 * xtol)
            slope = (growth(root + delta) - growth(root - delta)) / (2 * delta)
            return HopfPoint(root, eigenvalue, abs(eigenvalue.imag), slope, x)
    raise ConvergenceError(
        f"no complex pair of {system.name!r} crosses the imaginary axis between {low} and {high}"
    )


def critical_pair(eigenvalues: NDArray[np.complex128], frequency: float | None = None) -> int:
    """The index of the Hopf pair's member with Im > 0 among ``eigenvalues``: the one nearest
    ``i frequency`` [rad/s] where it is given (a Hopf point's own: beyond a double Hopf point
    another pair lies further right), else the rightmost."""
    upper = np.flatnonzero(eigenvalues.imag > 0)
    if frequency is None:
        return int(upper[np.argmax(eigenvalues.real[upper])])
    return int(upper[np.argmin(np.abs(eigenvalues[upper] - 1j * frequency))])


def first_lyapunov_coefficient(
    system: System,
    p: ArrayLike,
    equilibrium: ArrayLike,
    *,
    step: float | None = None,
    frequency: float | None = None,
) -> float:
    """The first Lyapunov coefficient l1 of a Hopf point (Kuznetsov, Elements of Applied
    Bifurcation Theory, 3rd ed., eq. 3.20): l1 < 0 supercritical (stable cycles appear where
    the equilibrium is unstable), l1 > 0 subcritical. Its size depends on the normalisation
    ``|q| = 1``: for ``z' = (mu + i omega) z + a z |z|^2`` with ``z = x + i y`` it is
    ``2 a / omega``.

    ``A q = i omega q``, ``A^T p = -i omega p``, ``<p, q> = 1``; the multilinear forms B and C
    of the Taylor expansion of f are evaluated by central differences of the vector field
    along complex directions (real and imaginary parts by polarisation), with ``step``
    (default: 1e-4 of the state's scale, at least 1e-6: third differences lose about
    ``eps / step^3`` to rounding, so much smaller steps are worse). ``frequency``: the Hopf
    pair's [rad/s] (see :func:`critical_pair`).
    """
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    x = np.asarray(equilibrium, dtype=np.float64)
    A = system.evaluate_jacobian(x, parameters)
    eigenvalues, right = np.linalg.eig(A)
    k = critical_pair(eigenvalues, frequency)
    omega = float(eigenvalues[k].imag)
    q = right[:, k]
    left_values, left = np.linalg.eig(A.T)
    j = int(np.argmin(np.abs(left_values - (-1j * omega))))
    p_vec = left[:, j]
    p_vec = p_vec / np.conj(np.vdot(p_vec, q))  # <p, q> = conj(p) . q = 1
    h = step if step is not None else max(1e-6, 1e-4 * max(1.0, float(np.abs(x).max())))

    def f(u: NDArray[np.float64]) -> NDArray[np.float64]:
        return system.evaluate(x + u, parameters)

    def bilinear_real(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        # d^2 f(x + s u + t v) / ds dt at 0, central differences.
        return (f(h * (u + v)) - f(h * (u - v)) - f(h * (v - u)) + f(-h * (u + v))) / (4 * h * h)

    def trilinear_real(u: NDArray[np.float64]) -> NDArray[np.float64]:
        # C(u, u, u) = d^3 f(x + s u) / ds^3 at 0.
        return (f(2 * h * u) - 2 * f(h * u) + 2 * f(-h * u) - f(-2 * h * u)) / (2 * h**3)

    def B(u: NDArray[Any], v: NDArray[Any]) -> NDArray[np.complex128]:
        ur, ui, vr, vi = u.real, u.imag, v.real, v.imag
        return (bilinear_real(ur, vr) - bilinear_real(ui, vi)) + 1j * (
            bilinear_real(ur, vi) + bilinear_real(ui, vr)
        )

    def C(u: NDArray[Any], v: NDArray[Any], w: NDArray[Any]) -> NDArray[np.complex128]:
        # Symmetric trilinear form from its cubic by polarisation over real directions.
        def real_form(
            a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]
        ) -> NDArray[np.float64]:
            return (
                trilinear_real(a + b + c)
                - trilinear_real(a + b - c)
                - trilinear_real(a - b + c)
                + trilinear_real(a - b - c)
            ) / 24.0

        total = np.zeros(x.size, dtype=np.complex128)
        for part_u, weight_u in ((u.real, 1.0), (u.imag, 1j)):
            for part_v, weight_v in ((v.real, 1.0), (v.imag, 1j)):
                for part_w, weight_w in ((w.real, 1.0), (w.imag, 1j)):
                    total += weight_u * weight_v * weight_w * real_form(part_u, part_v, part_w)
        return total

    n = x.size
    identity = np.eye(n)
    q_bar = np.conj(q)
    term_c = np.vdot(p_vec, C(q, q, q_bar))
    term_b1 = np.vdot(p_vec, B(q, np.linalg.solve(A, B(q, q_bar))))
    term_b2 = np.vdot(p_vec, B(q_bar, np.linalg.solve(2j * omega * identity - A, B(q, q))))
    return float((term_c - 2 * term_b1 + term_b2).real / (2 * omega))
