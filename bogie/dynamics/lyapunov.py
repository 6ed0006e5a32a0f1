"""Lyapunov exponents of any system with variational equations.

- :func:`lyapunov_spectrum`: the ``k`` largest exponents by integrating ``k`` tangent vectors
  with the state (the system's variational equations) and re-orthonormalising them by QR every
  ``interval`` seconds (Benettin, Galgani, Giorgilli & Strelcyn 1980; Shimada & Nagashima 1979):
  ``lambda_i = (1 / t) sum log |R_ii|``. Returns the running estimates (for the convergence
  plot) and an error estimate: the spread (max - min) of each running estimate over the last
  quarter of the time.
- :func:`maximal_exponent_two_trajectories`: the largest exponent from the separation of two
  nearby trajectories, renormalised every ``interval`` (an independent check that does not use
  the Jacobian).

The tangent vectors are part of the integrated state, so the error control covers them; the
located switching points of the system keep every step on one smooth piece of the vector field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.integration import integrate
from bogie.dynamics.system import System
from bogie.errors import InputError, IntegrationError


@dataclass(frozen=True)
class LyapunovResult:
    """Exponents [1/s] (largest first), their running estimates and an error estimate."""

    exponents: NDArray[np.float64]  # (k,)
    times: NDArray[np.float64]  # (m,) [s] since the end of the transient
    running: NDArray[np.float64]  # (m, k) estimates at those times
    error: NDArray[np.float64]  # (k,) spread of the running estimate over the last quarter
    final_state: NDArray[np.float64]
    method: str

    def as_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "exponents": self.exponents.tolist(),
            "error": self.error.tolist(),
            "times": self.times.tolist(),
            "running": self.running.tolist(),
        }


def _check_times(duration: float, interval: float, transient: float) -> None:
    for name, value, low in (("duration", duration, 0.0), ("interval", interval, 0.0)):
        if not (math.isfinite(value) and value > low):
            raise InputError(f"{name} must be finite and > 0 s; got {name}={value!r}")
    if not (math.isfinite(transient) and transient >= 0):
        raise InputError(f"transient must be finite and >= 0 s; got transient={transient!r}")
    if interval > duration:
        raise InputError(f"interval ({interval} s) must not exceed duration ({duration} s)")


def _schedule(duration: float, interval: float) -> tuple[float, NDArray[np.float64]]:
    """The renormalisation interval that divides ``duration`` evenly near ``interval``, and
    the times of the renormalisations."""
    steps = max(1, round(duration / interval))
    step = duration / steps
    return step, step * np.arange(1, steps + 1, dtype=np.float64)


def _spread(running: NDArray[np.float64]) -> NDArray[np.float64]:
    tail = running[-max(1, running.shape[0] // 4) :]
    return np.asarray(tail.max(axis=0) - tail.min(axis=0), dtype=np.float64)


def _settle(
    system: System,
    p: NDArray[np.float64],
    y0: NDArray[np.float64],
    transient: float,
    options: dict[str, Any],
) -> NDArray[np.float64]:
    if transient <= 0:
        return y0
    result = integrate(system, p, y0, transient, **options)
    if not result.success:
        raise IntegrationError(f"transient: {result.message}")
    return result.y_final


def lyapunov_spectrum(
    system: System,
    p: ArrayLike,
    y0: ArrayLike,
    *,
    count: int = 1,
    duration: float = 100.0,
    interval: float = 0.5,
    transient: float = 0.0,
    seed: int = 0,
    **options: Any,
) -> LyapunovResult:
    """The ``count`` largest Lyapunov exponents [1/s] of ``system`` at parameters ``p``, over
    ``duration`` seconds after a ``transient``, re-orthonormalising every ``interval`` seconds.

    ``options`` go to :func:`bogie.dynamics.integrate` (method, rtol, atol, ...). A numerical
    failure raises :class:`IntegrationError` (the estimate would be meaningless).
    """
    n = system.dimension
    if not 1 <= count <= n:
        raise InputError(f"count must be in [1, {n}]; got {count}")
    _check_times(duration, interval, transient)
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    state = _settle(system, parameters, np.array(y0, dtype=np.float64), transient, options)
    tangent = system.tangent_system(count)

    rng = np.random.default_rng(seed)
    basis, _ = np.linalg.qr(rng.normal(size=(n, count)))
    step, times = _schedule(duration, interval)
    steps = times.size
    log_sums = np.zeros(count)
    running = np.empty((steps, count))
    for k in range(steps):
        augmented = np.concatenate([state, basis.T.ravel()])
        result = integrate(tangent, parameters, augmented, step, **options)
        if not result.success:
            raise IntegrationError(f"at t = {k * step:.6g} s after the transient: {result.message}")
        state = result.y_final[:n]
        evolved = result.y_final[n:].reshape(count, n).T  # columns: the tangent vectors
        basis, R = np.linalg.qr(evolved)
        diagonal = np.diag(R)
        # Keep the orientation (R_ii > 0) so that Q is the continuous Gram-Schmidt frame.
        basis = basis * np.sign(diagonal)
        log_sums += np.log(np.abs(diagonal))
        running[k] = log_sums / times[k]
    return LyapunovResult(
        exponents=running[-1].copy(),
        times=times,
        running=running,
        error=_spread(running),
        final_state=state,
        method="Benettin QR",
    )


def maximal_exponent_two_trajectories(
    system: System,
    p: ArrayLike,
    y0: ArrayLike,
    *,
    duration: float = 100.0,
    interval: float = 0.5,
    transient: float = 0.0,
    separation: float = 1e-6,
    seed: int = 0,
    **options: Any,
) -> LyapunovResult:
    """The largest exponent from two trajectories ``separation`` apart (relative to the state's
    size), the distance renormalised every ``interval`` seconds (Benettin et al. 1976)."""
    _check_times(duration, interval, transient)
    if not (math.isfinite(separation) and 0 < separation < 1e-2):
        raise InputError(f"separation must be in (0, 1e-2); got {separation!r}")
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    state = _settle(system, parameters, np.array(y0, dtype=np.float64), transient, options)
    d0 = separation * max(1.0, float(np.linalg.norm(state)))
    direction = np.random.default_rng(seed).normal(size=state.size)
    other = state + d0 * direction / np.linalg.norm(direction)
    step, times = _schedule(duration, interval)
    steps = times.size
    log_sum = 0.0
    running = np.empty((steps, 1))
    for k in range(steps):
        a = integrate(system, parameters, state, step, **options)
        b = integrate(system, parameters, other, step, **options)
        for result in (a, b):
            if not result.success:
                raise IntegrationError(f"at t = {k * step:.6g} s: {result.message}")
        state = a.y_final
        gap = b.y_final - state
        distance = float(np.linalg.norm(gap))
        log_sum += math.log(distance / d0)
        other = state + gap * (d0 / distance)
        running[k, 0] = log_sum / times[k]
    return LyapunovResult(
        exponents=running[-1].copy(),
        times=times,
        running=running,
        error=_spread(running),
        final_state=state,
        method="two trajectories",
    )
