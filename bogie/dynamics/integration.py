"""Python front of the compiled integrator: validated options in, plain result objects out."""

from __future__ import annotations

import inspect
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics import rk
from bogie.dynamics.system import System, no_switches
from bogie.dynamics.tableaux import PAIRS
from bogie.errors import InputError, IntegrationError

MAX_SAMPLES = 20_000_000  # rows of sampled output one call may allocate

STATUS_NAMES = {
    rk.STATUS_SUCCESS: "success",
    rk.STATUS_MAX_STEPS: "max_steps",
    rk.STATUS_STEP_UNDERFLOW: "step_size_underflow",
    rk.STATUS_NON_FINITE: "non_finite",
}


@dataclass(frozen=True)
class Section:
    """The hyperplane ``normal . y = 0``, crossed in ``direction`` (+1 up, -1 down, 0 both).

    Each crossing is labelled section 1 where ``side . y >= 0`` and section 2 elsewhere (the
    bogie's Sigma1/Sigma2 pair: ``dyt = 0`` split by the sign of ``yt``).
    """

    normal: NDArray[np.float64]
    side: NDArray[np.float64]
    direction: int = 0

    @classmethod
    def zero_of(
        cls, dimension: int, index: int, side_index: int | None = None, direction: int = 0
    ) -> Section:
        """Section ``y[index] = 0``, split by the sign of ``y[side_index]``."""
        for name, value in (("index", index), ("side_index", side_index)):
            if value is not None and not 0 <= value < dimension:
                raise InputError(f"{name} must be in [0, {dimension}); got {value}")
        normal = np.zeros(dimension)
        normal[index] = 1.0
        side = np.zeros(dimension)
        if side_index is not None:
            side[side_index] = 1.0
        return cls(normal=normal, side=side, direction=direction)


@dataclass(frozen=True)
class Crossings:
    """Section crossings: times ``t`` (k,) [s], states ``y`` (k, n), ``section`` (k,) in {1, 2}."""

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    section: NDArray[np.int8]

    def on(self, section: int) -> Crossings:
        """The crossings of one section only."""
        mask = self.section == section
        return Crossings(self.t[mask], self.y[mask], self.section[mask])

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class StepStatistics:
    """Work done by one integration."""

    steps: int  # accepted steps
    rejected_steps: int
    rhs_evaluations: int
    switches_located: int  # steps cut to end on a switching point
    crossings: int

    def as_dict(self) -> dict[str, int]:
        return {
            "steps": self.steps,
            "rejected_steps": self.rejected_steps,
            "rhs_evaluations": self.rhs_evaluations,
            "switches_located": self.switches_located,
            "crossings": self.crossings,
        }


@dataclass(frozen=True, kw_only=True)
class Outcome:
    """How a computation ended, the part every result shares (as scipy's ``OdeResult`` has
    ``status``, ``message`` and ``nfev``): ``status`` is ``"success"`` or the failure (for an
    integration ``"max_steps"``, ``"step_size_underflow"`` or ``"non_finite"``), ``message``
    says where and why, ``stats`` counts the work.

    Results inherit it: its fields are keyword-only, so they follow a result's own fields and
    take no place in its positional order. :meth:`outcome` passes them on to another result.
    """

    status: str
    message: str
    stats: StepStatistics

    @property
    def success(self) -> bool:
        return self.status == "success"

    def raise_for_status(self) -> Self:
        """Return self, or raise :class:`IntegrationError` with the message on failure."""
        if not self.success:
            raise IntegrationError(self.message)
        return self

    def outcome(self) -> dict[str, Any]:
        """The fields of :class:`Outcome`, by name: ``Result(..., **other.outcome())``."""
        return {"status": self.status, "message": self.message, "stats": self.stats}


class DeprecatedPeaks:
    """The old name of ``amplitudes`` (``peaks`` are a spectrum's lines), for one release."""

    amplitudes: NDArray[np.float64]

    @property
    def peaks(self) -> NDArray[np.float64]:
        warnings.warn(
            f"{type(self).__name__}.peaks is deprecated: use .amplitudes",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.amplitudes


@dataclass(frozen=True)
class Trajectory(DeprecatedPeaks, Outcome):
    """The result of :func:`integrate`.

    ``t`` (m,) and ``y`` (m, n) are the uniform samples (empty when none were asked for);
    ``t_final``/``y_final`` the state where integration stopped; ``amplitudes`` the largest
    ``|y_i|`` reached (at the step ends and crossings); ``status``, ``message`` and ``stats``
    as in :class:`Outcome`.
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    crossings: Crossings
    t_final: float
    y_final: NDArray[np.float64]
    last_step: float
    method: str
    amplitudes: NDArray[np.float64]  # (n,) largest |y_i| at y0, the step ends and crossings

    @classmethod
    def extended(cls, trajectory: Trajectory, **more: Any) -> Self:
        """A result of a subclass: the fields of ``trajectory`` and the subclass's ``more``."""
        return cls(**{f.name: getattr(trajectory, f.name) for f in fields(trajectory)}, **more)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"{name} must be finite and > 0; got {name}={value!r}")
    return value


def _state(y0: ArrayLike, dimension: int) -> NDArray[np.float64]:
    try:
        state = np.array(y0, dtype=np.float64).copy()
    except (TypeError, ValueError) as exc:
        raise InputError(f"initial state must be an array of {dimension} numbers: {exc}") from exc
    if state.shape != (dimension,):
        raise InputError(f"initial state must have shape ({dimension},); got {state.shape}")
    if not np.all(np.isfinite(state)):
        bad = [int(i) for i in np.flatnonzero(~np.isfinite(state))]
        raise InputError(f"initial state must be finite; non-finite components {bad}")
    return state


def _tolerances(rtol: float, atol: ArrayLike, dimension: int) -> tuple[float, NDArray[np.float64]]:
    rtol = float(rtol)
    if not (1e-14 <= rtol < 1.0):
        raise InputError(f"rtol must satisfy 1e-14 <= rtol < 1; got rtol={rtol!r}")
    atol_array = np.broadcast_to(np.asarray(atol, dtype=np.float64), (dimension,)).copy()
    if not np.all(np.isfinite(atol_array)) or np.any(atol_array <= 0.0):
        raise InputError(f"atol must be finite and > 0 (scalar or shape ({dimension},))")
    return rtol, atol_array


def integrate(
    system: System,
    p: ArrayLike,
    y0: ArrayLike,
    t_end: float,
    *,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: ArrayLike = 1e-12,
    sample_rate: float | None = None,
    section: Section | None = None,
    locate_switches: bool = True,
    max_steps: int = 10_000_000,
    first_step: float | None = None,
    max_step: float = math.inf,
    frozen_pieces: Mapping[int, bool] | None = None,
) -> Trajectory:
    """Integrate ``dy/dt = f(y, p)`` of ``system`` from ``t = 0`` (state ``y0``) to ``t_end``.

    Parameters
    ----------
    p : array, shape (k,)
        The system's flat parameter vector.
    y0 : array, shape (n,)
    t_end : float
        End time [s], > 0.
    method : "DOP853" (default, orders 8(5,3), dense output of order 7) or "DOP5"
        (Dormand-Prince 5(4), dense output of order 4).
    rtol, atol : error tolerances; the scaled RMS norm of the local error is kept <= 1 with
        scale ``atol + rtol * max(|y_old|, |y_new|)`` per component.
    sample_rate : float, optional
        Samples per second of the uniform output ``t = 0, 1/rate, ...`` (dense output).
    section : Section, optional
        Hyperplane whose crossings are located on the dense output.
    locate_switches : bool
        Cut steps to end on the system's switching points (kinks of ``f``).
    frozen_pieces : mapping, optional
        ``{j: side}``: keep switching function ``j`` on one piece throughout (``True``: the
        piece where it is >= 0), its formula continued past the surface: the smooth system
        on which a grazing orbit is located.
    max_steps : int
        Bound on step attempts; reaching it ends with status ``"max_steps"``.

    Misuse raises :class:`InputError`; numerical failure is reported in ``status``/``message``.
    """
    plan = _Plan.of(
        system,
        p,
        t_end,
        method=method,
        rtol=rtol,
        atol=atol,
        sample_rate=sample_rate,
        section=section,
        locate_switches=locate_switches,
        max_steps=max_steps,
        first_step=0.0 if first_step is None else _positive("first_step", first_step),
        max_step=max_step,
        frozen_pieces=frozen_pieces,
    )
    raw = rk.integrate_compiled(
        *plan.functions,
        plan.parameters,
        _state(y0, system.dimension),
        plan.t_end,
        plan.control,
        plan.recording,
        plan.switching,
    )
    return plan.trajectory(
        raw.status,
        raw.t_final,
        raw.y_final,
        raw.samples[: raw.n_filled],
        Crossings(raw.crossing_t, raw.crossing_y, raw.crossing_section),
        raw.stats,
        raw.last_step,
        raw.peaks,
    )


def integrate_many(
    system: System,
    p: ArrayLike,
    states: ArrayLike,
    t_end: float,
    *,
    first_steps: ArrayLike | None = None,
    **options: Any,
) -> list[Trajectory]:
    """:func:`integrate` from each row of ``states`` (m, n) to ``t_end``, in one compiled call
    (no samples): the trajectories of an ensemble stepped on together, each with its own step
    sizes and section crossings. ``first_steps`` (m,) [s] starts each with its own first step
    (0: Hairer's initial step), e.g. the ``last_step`` of its previous call, so that an
    ensemble integrated in segments goes on with the steps it had. ``options`` are
    :func:`integrate`'s but ``sample_rate`` and ``first_step``. Each row's trajectory is the one
    :func:`integrate` gives from it with ``first_step`` its ``first_steps`` entry, bit for bit:
    no row depends on the others."""
    for name in ("sample_rate", "first_step"):
        if name in options:
            raise InputError(f"integrate_many takes no {name} (per row: first_steps)")
    n = system.dimension
    rows = np.array(states, dtype=np.float64, ndmin=2)
    if rows.ndim != 2 or rows.shape[1] != n:
        raise InputError(f"states must have shape (m, {n}); got {np.shape(states)}")
    if not np.all(np.isfinite(rows)):
        raise InputError("initial states must be finite")
    steps = np.zeros(len(rows)) if first_steps is None else np.array(first_steps, dtype=float)
    if steps.shape != (len(rows),) or not np.all(np.isfinite(steps) & (steps >= 0.0)):
        raise InputError(f"first_steps must be {len(rows)} finite numbers >= 0 (0: Hairer's)")
    unknown = sorted(set(options) - set(_INTEGRATE_DEFAULTS))
    if unknown:
        raise InputError(f"integrate_many takes no {', '.join(unknown)}")
    given = {**_INTEGRATE_DEFAULTS, **options, "sample_rate": None, "first_step": 0.0}
    plan = _Plan.of(system, p, t_end, **given)
    status, t_final, y_final, last_step, peaks, stats, offsets, cross_t, cross_y, cross_s = (
        rk.integrate_rows(
            *plan.functions,
            plan.parameters,
            rows,
            steps,
            plan.t_end,
            plan.control,
            plan.recording,
            plan.switching,
        )
    )
    no_samples = np.zeros((0, n))
    trajectories = []
    for row in range(len(rows)):
        cut = slice(offsets[row], offsets[row + 1])
        trajectories.append(
            plan.trajectory(
                status[row],
                t_final[row],
                y_final[row],
                no_samples,
                Crossings(cross_t[cut], cross_y[cut], cross_s[cut]),
                stats[row],
                last_step[row],
                peaks[row],
            )
        )
    return trajectories


# integrate()'s options and their defaults, as its signature declares them (integrate_many's)
_INTEGRATE_DEFAULTS = {
    name: parameter.default
    for name, parameter in inspect.signature(integrate).parameters.items()
    if parameter.kind is inspect.Parameter.KEYWORD_ONLY
}


@dataclass(frozen=True)
class _Plan:
    """The validated arguments of the compiled integrator, and how its raw result is read."""

    system: System
    functions: tuple[Any, Any]  # the right-hand side and the switching functions
    parameters: NDArray[np.float64]
    t_end: float
    control: rk.StepControl
    recording: rk.Recording
    switching: rk.Switching
    method: str
    sample_dt: float

    @classmethod
    def of(
        cls,
        system: System,
        p: ArrayLike,
        t_end: float,
        *,
        method: str,
        rtol: float,
        atol: ArrayLike,
        sample_rate: float | None,
        section: Section | None,
        locate_switches: bool,
        max_steps: int,
        first_step: float,  # [s] 0: Hairer's initial step
        max_step: float,
        frozen_pieces: Mapping[int, bool] | None,
    ) -> _Plan:
        """The plan of :func:`integrate`'s arguments (its defaults are the only ones)."""
        n = system.dimension
        pair = PAIRS.get(method.upper()) if isinstance(method, str) else None
        if pair is None:
            raise InputError(f"method must be one of {sorted(set(PAIRS))}; got {method!r}")
        parameters = np.ascontiguousarray(p, dtype=np.float64)
        if parameters.ndim != 1:
            raise InputError(f"parameter vector must be 1-D; got shape {parameters.shape}")
        t_end = _positive("t_end", t_end)
        rtol, atol_array = _tolerances(rtol, atol, n)
        if max_steps < 1:
            raise InputError(f"max_steps must be >= 1; got {max_steps}")
        max_step = float(max_step)
        if not max_step > 0.0:
            raise InputError(f"max_step must be > 0; got {max_step!r}")

        if sample_rate is None:
            sample_dt, n_samples = 1.0, 0
        else:
            sample_dt = 1.0 / _positive("sample_rate", sample_rate)
            n_samples = math.floor(t_end / sample_dt * (1.0 + 1e-12)) + 1
            if n_samples > MAX_SAMPLES:
                raise InputError(
                    f"t_end * sample_rate asks for {n_samples} samples; at most {MAX_SAMPLES} "
                    "allowed"
                )

        if section is None:
            normal, side, direction, use_section = np.zeros(n), np.zeros(n), 0, False
        else:
            normal = np.ascontiguousarray(section.normal, dtype=np.float64)
            side = np.ascontiguousarray(section.side, dtype=np.float64)
            if normal.shape != (n,) or side.shape != (n,):
                raise InputError(f"section normal and side must have shape ({n},)")
            if section.direction not in (-1, 0, 1):
                raise InputError(f"section direction must be -1, 0 or 1; got {section.direction}")
            direction, use_section = int(section.direction), True

        switches = system.switches if system.switches is not None else no_switches
        n_switches = system.n_switches if system.switches is not None else 0
        frozen = np.full(max(n_switches, 1), -1.0)
        for j, piece in (frozen_pieces or {}).items():
            if not 0 <= j < n_switches or not locate_switches:
                raise InputError(
                    f"no switching function {j} to freeze (located: {locate_switches})"
                )
            frozen[j] = 1.0 if piece else 0.0

        control = rk.StepControl.of(
            pair,
            rtol=rtol,
            atol=atol_array,
            first_step=first_step,
            max_step=max_step,
            max_steps=int(max_steps),
        )
        recording = rk.Recording(sample_dt, n_samples, normal, side, direction, use_section)
        switching = rk.Switching(n_switches, bool(locate_switches), frozen)
        return cls(
            system,
            (system.rhs, switches),
            parameters,
            t_end,
            control,
            recording,
            switching,
            pair.name,
            sample_dt,
        )

    def trajectory(
        self,
        status: int,
        t_final: float,
        y_final: NDArray[np.float64],
        samples: NDArray[np.float64],
        crossings: Crossings,
        stats: NDArray[np.int64],
        last_step: float,
        peaks: NDArray[np.float64],
    ) -> Trajectory:
        name = STATUS_NAMES[int(status)]
        message = _message(
            name, float(t_final), float(last_step), self.control.max_steps, self.system.name
        )
        return Trajectory(
            t=np.arange(len(samples), dtype=np.float64) * self.sample_dt,
            y=samples,
            crossings=crossings,
            stats=StepStatistics(*(int(value) for value in stats)),
            status=name,
            message=message,
            t_final=float(t_final),
            y_final=y_final,
            last_step=float(last_step),
            method=self.method,
            amplitudes=peaks,
        )


def _message(status: str, t: float, h: float, max_steps: int, name: str) -> str:
    if status == "success":
        return f"integrated {name} to t = {t:.6g} s"
    if status == "max_steps":
        return f"stopped at t = {t:.9g} s: max_steps = {max_steps} step attempts used"
    if status == "step_size_underflow":
        return (
            f"step size underflow at t = {t:.9g} s (h = {h:.3g} s): the error test cannot be met; "
            "the solution may be singular or the tolerances too tight"
        )
    return f"non-finite state near t = {t:.9g} s (h = {h:.3g} s): the solution diverged"
