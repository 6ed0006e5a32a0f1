"""Compiled adaptive embedded Runge-Kutta integration with dense output, section crossings and
located switching points.

The one entry point, :func:`integrate_compiled`, is generic (its options and its result are the
named tuples :class:`StepControl`, :class:`Recording`, :class:`Switching` and
:class:`CompiledTrajectory`): the right-hand side ``f`` and the
switching functions ``g`` arrive as numba first-class functions (``cfunc``s of
:data:`bogie.dynamics.system.SYSTEM_FUNCTION`), the pair's coefficients as arrays
(:mod:`bogie.dynamics.tableaux`). Being typed by signature, not by the function object, the
compiled code is cached on disk once for all systems.

Algorithms (Hairer, Norsett & Wanner, Solving ODEs I, 2nd ed.):
- step-size control: Hairer's PI controller of DOPRI5/DOP853 (section II.4 and IV.2), initial
  step by the algorithm of section II.4 (``hinit``);
- dense output: the continuous extensions of section II.6 (order 4 for DOP5, 7 for DOP853);
- section crossings: roots of ``normal . y(t)`` on the dense output, bracketed by a sign change
  over an accepted step and refined by the Illinois method;
- switching points (where ``f`` has a kink, e.g. the flange force at ``|yw| = eta``): the
  integrator appends one flag per switching function to the parameter vector (1 on the side
  where the function is >= 0) and the vector field evaluates the piece the flags name. A step
  whose end lies beyond a switching point is located on the dense output and redone to end
  there; the flag changes between steps. So no step mixes two pieces, the error estimate never
  sees a kink, and the tangent dynamics (whose derivative jumps at a kink) stay accurate.
  A touch inside one step (both ends on the same side) is caught where the end slopes of a
  switching function point at an extremum toward its surface: the extremum is found on the
  dense output, and the step is cut at the first crossing. The new piece after a switching
  point is the one the flow enters there (the field is continuous, so the slope of the
  switching function is the same on both pieces), from the next step on.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from bogie.dynamics import rk_kernels
from bogie.dynamics.pointers import data_pointer, row_pointer
from bogie.dynamics.tableaux import TABLEAUX, RungeKuttaPair

STATUS_SUCCESS = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_UNDERFLOW = 2
STATUS_NON_FINITE = 3

# Stats vector layout.
STAT_STEPS = 0
STAT_REJECTED = 1
STAT_RHS_EVALUATIONS = 2
STAT_SWITCHES = 3
STAT_CROSSINGS = 4
N_STATS = 5

_EPS = 2.220446049250313e-16
_ROOT_MAX_ITERATIONS = 200


# Method id: the position of the pair in TABLEAUX, as in the generated dispatch
# (rk_kernels.attempt and rk_kernels.build_dense).
METHOD_IDS = {pair.name: method for method, pair in enumerate(TABLEAUX)}
# Rows of K (stages, f(y_new), extra dense stages) and of F (interpolation coefficients).
_K_ROWS = tuple(int(pair.D.shape[1]) for pair in TABLEAUX)
_F_ROWS = tuple(3 + int(pair.D.shape[0]) for pair in TABLEAUX)
_STAGES = tuple(pair.stages for pair in TABLEAUX)


@njit(cache=True, error_model="numpy")
def _dense_state(F, y, theta, out, n):
    """State at ``t0 + theta h`` from the nested interpolation form (see tableaux)."""
    m = F.shape[0]
    one_minus = 1.0 - theta
    for i in range(n):
        acc = 0.0
        for r in range(m - 1, -1, -1):
            acc += F[r, i]
            if r % 2 == 0:
                acc *= theta
            else:
                acc *= one_minus
        out[i] = y[i] + acc


@njit(cache=True, error_model="numpy")
def _dot(a, b, n):
    acc = 0.0
    for i in range(n):
        acc += a[i] * b[i]
    return acc


@njit(cache=True, error_model="numpy")
def _section_value(F, y, theta, normal, buffer, n):
    _dense_state(F, y, theta, buffer, n)
    return _dot(normal, buffer, n)


@njit(cache=True, error_model="numpy")
def _switch_value(g, p, F, y, theta, index, buffer, g_buffer, n):
    _dense_state(F, y, theta, buffer, n)
    g(n, data_pointer(buffer), p.size, data_pointer(p), data_pointer(g_buffer))
    return g_buffer[index]


@njit(cache=True, error_model="numpy")
def _switch_slope(g, p, y, K, row, index, value, h, buffer, g_buffer, n):
    """``h d g_index / dt`` at ``y`` (whose vector field is ``K[row]``), by a forward
    difference along the flow."""
    eps = 1e-6 * h
    for i in range(n):
        buffer[i] = y[i] + eps * K[row, i]
    g(n, data_pointer(buffer), p.size, data_pointer(p), data_pointer(g_buffer))
    return (g_buffer[index] - value) / eps * h


@njit(cache=True, error_model="numpy")
def _exit_after_touch(
    g, p, F, K, y, y_new, index, g0, g1, positive, n_stages, h, time_tol, buffer, g_buffer, n
):
    """For a step that begins on switching surface ``index`` (flagged ``positive``) and ends on
    the other side: theta of its exit after an excursion to the flagged side, or 0 if it
    makes none (it leaves at once)."""
    d0 = _switch_slope(g, p, y, K, 0, index, g0, h, buffer, g_buffer, n)
    d1 = _switch_slope(g, p, y_new, K, n_stages, index, g1, h, buffer, g_buffer, n)
    toward = 1.0 if positive else -1.0  # into the flagged side, seen in g
    if not (toward * d0 > 0.0 and toward * d1 < 0.0):
        return 0.0
    extremum, value = _dense_extremum(g, p, F, y, index, toward, buffer, g_buffer, n)
    if (value >= 0.0) != positive:
        return 0.0
    return _illinois(
        1, g, p, F, y, y, index, value, g1, extremum, 1.0, h, time_tol, buffer, g_buffer, n
    )


@njit(cache=True, error_model="numpy")
def _dense_extremum(g, p, F, y, index, toward, buffer, g_buffer, n):
    """Theta in [0, 1] where ``toward * g_index`` is largest on the dense output, and g there
    (golden-section search: g has one extremum in the step, its end slopes say so)."""
    ratio = 0.6180339887498949
    a = 0.0
    b = 1.0
    c = b - ratio * (b - a)
    d = a + ratio * (b - a)
    fc = toward * _switch_value(g, p, F, y, c, index, buffer, g_buffer, n)
    fd = toward * _switch_value(g, p, F, y, d, index, buffer, g_buffer, n)
    for _ in range(60):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = toward * _switch_value(g, p, F, y, c, index, buffer, g_buffer, n)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = toward * _switch_value(g, p, F, y, d, index, buffer, g_buffer, n)
    theta = 0.5 * (a + b)
    return theta, _switch_value(g, p, F, y, theta, index, buffer, g_buffer, n)


@njit(cache=True, error_model="numpy")
def _illinois(
    kind, g, p, F, y, normal, index, f_a, f_b, lower, upper, h, time_tol, buffer, g_buffer, n
):
    """Root in theta in [lower, upper] of a section (kind 0) or switching function (kind 1) on
    the dense output, given its values ``f_a`` at ``lower`` and ``f_b`` at ``upper`` of
    opposite signs."""
    a = lower
    b = upper
    side = 0
    c = 0.5
    for _ in range(_ROOT_MAX_ITERATIONS):
        if abs(b - a) * abs(h) <= time_tol:
            break
        c = (f_a * b - f_b * a) / (f_a - f_b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        if kind == 0:
            f_c = _section_value(F, y, c, normal, buffer, n)
        else:
            f_c = _switch_value(g, p, F, y, c, index, buffer, g_buffer, n)
        if f_c == 0.0:
            return c
        if f_c * f_b > 0.0:
            b = c
            f_b = f_c
            if side == -1:
                f_a *= 0.5
            side = -1
        else:
            a = c
            f_a = f_c
            if side == 1:
                f_b *= 0.5
            side = 1
    return 0.5 * (a + b)


@njit(cache=True, error_model="numpy")
def _grown(cross_t, cross_y, cross_section, filled, capacity):
    """The crossings' buffers (times, states, section labels) with room for ``capacity``, their
    first ``filled`` entries kept."""
    n = cross_y.shape[1]
    new_t = np.empty(capacity)
    new_y = np.empty((capacity, n))
    new_s = np.empty(capacity, dtype=np.int8)
    for k in range(filled):
        new_t[k] = cross_t[k]
        new_s[k] = cross_section[k]
        for i in range(n):
            new_y[k, i] = cross_y[k, i]
    return new_t, new_y, new_s


@njit(cache=True, error_model="numpy")
def _initial_step(f, p, y, f0, order, rtol, atol, h_max, t_span, y_stage, f_stage, n):
    """Hairer's ``hinit``: a first step from the local scale of ``y`` and ``f``."""
    dnf = 0.0
    dny = 0.0
    for i in range(n):
        scale = atol[i] + rtol * abs(y[i])
        dnf += (f0[i] / scale) ** 2
        dny += (y[i] / scale) ** 2
    if dnf <= 1e-10 or dny <= 1e-10:
        h = 1e-6
    else:
        h = math.sqrt(dny / dnf) * 0.01
    h = min(h, h_max, t_span)
    for i in range(n):
        y_stage[i] = y[i] + h * f0[i]
    f(n, data_pointer(y_stage), p.size, data_pointer(p), data_pointer(f_stage))
    der2 = 0.0
    for i in range(n):
        scale = atol[i] + rtol * abs(y[i])
        der2 += ((f_stage[i] - f0[i]) / scale) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    if der12 <= 1e-15:
        h1 = max(1e-6, abs(h) * 1e-3)
    else:
        h1 = (0.01 / der12) ** (1.0 / (order + 1))
    return min(100.0 * h, h1, h_max, t_span)


class StepControl(NamedTuple):
    """How the steps are taken: the pair (its method id, the position in ``TABLEAUX``, and its
    step-size control constants, see :class:`bogie.dynamics.tableaux.RungeKuttaPair`) and the
    caller's tolerances and bounds."""

    method: int
    error_order: int
    beta: float
    fac_min: float
    fac_max: float
    safety: float
    rtol: float
    atol: NDArray[np.float64]  # (n,)
    first_step: float  # [s]; 0: Hairer's initial step
    max_step: float  # [s]
    max_steps: int  # bound on step attempts

    @classmethod
    def of(cls, pair: RungeKuttaPair, **tolerances: Any) -> StepControl:
        """The control of ``pair`` with the tolerances and bounds named in ``tolerances``."""
        return cls(
            METHOD_IDS[pair.name],
            int(pair.error_order),
            float(pair.beta),
            float(pair.fac_min),
            float(pair.fac_max),
            float(pair.safety),
            **tolerances,
        )


class Recording(NamedTuple):
    """What is kept besides the end: ``n_samples`` uniform samples ``sample_dt`` [s] apart, and
    the crossings of the section ``normal . y = 0`` (``direction`` +1: increasing only, -1:
    decreasing only, 0: both), labelled 1 where ``side . y >= 0``, else 2."""

    sample_dt: float
    n_samples: int
    normal: NDArray[np.float64]  # (n,)
    side: NDArray[np.float64]  # (n,)
    direction: int
    use_section: bool


class Switching(NamedTuple):
    """The system's ``n_switches`` switching functions: ``locate`` cuts steps to end on their
    zeros; ``frozen[j]`` >= 0 holds the piece of function ``j`` at that flag for the whole
    integration (the field is then smooth across that surface: its piece continued past it),
    -1 lets it switch."""

    n_switches: int
    locate: bool
    frozen: NDArray[np.float64]  # (max(n_switches, 1),)


class CompiledTrajectory(NamedTuple):
    """What :func:`integrate_compiled` returns: the status code (``STATUS_*``), the time and
    state where it stopped, the samples (the first ``n_filled`` rows of ``samples`` filled:
    ``samples[k]`` is the state at ``k * sample_dt``), the crossings' times, states and
    section labels, the statistics (``STAT_*`` layout), the last step size, and ``peaks``, the
    largest ``|y_i|`` over the accepted step ends and the crossings (steps resolve the motion,
    and a crossing of ``dx/dt = 0`` is an extremum of ``x``)."""

    status: int
    t_final: float
    y_final: NDArray[np.float64]  # (n,)
    samples: NDArray[np.float64]  # (n_samples, n)
    n_filled: int
    crossing_t: NDArray[np.float64]  # (k,) [s]
    crossing_y: NDArray[np.float64]  # (k, n)
    crossing_section: NDArray[np.int8]  # (k,) in {1, 2}
    stats: NDArray[np.int64]  # (N_STATS,)
    last_step: float  # [s]
    peaks: NDArray[np.float64]  # (n,)


@njit(cache=True, error_model="numpy")
def integrate_compiled(f, g, p, y0, t_end, control, recording, switching):
    """Integrate the autonomous system ``dy/dt = f(y, p)`` from ``t = 0`` to ``t_end`` with
    the steps of ``control`` (:class:`StepControl`), keeping what ``recording`` asks for
    (:class:`Recording`), on the pieces of the switching functions ``g`` that ``switching``
    describes (:class:`Switching`). Returns a :class:`CompiledTrajectory`.
    """
    method = control.method
    error_order = control.error_order
    beta = control.beta
    fac_min = control.fac_min
    fac_max = control.fac_max
    safety = control.safety
    rtol = control.rtol
    atol = control.atol
    h_first = control.first_step
    h_max = control.max_step
    max_steps = control.max_steps
    sample_dt = recording.sample_dt
    n_samples = recording.n_samples
    normal = recording.normal
    side = recording.side
    direction = recording.direction
    use_section = recording.use_section
    n_switches = switching.n_switches
    locate_switches = switching.locate
    frozen = switching.frozen

    n = y0.size
    n_stages = _STAGES[method]
    K = np.zeros((_K_ROWS[method], n))
    F = np.zeros((_F_ROWS[method], n))
    y = y0.copy()
    y_new = np.empty(n)
    y_stage = np.empty(n)
    buffer = np.empty(n)
    g_old = np.empty(max(n_switches, 1))
    g_new = np.empty(max(n_switches, 1))
    g_scratch = np.empty(max(n_switches, 1))
    stats = np.zeros(N_STATS, dtype=np.int64)
    peaks = np.abs(y0)  # running max |y_i| over the accepted step ends

    samples = np.empty((n_samples, n))
    n_filled = 0
    capacity = 64
    cross_t = np.empty(capacity)
    cross_y = np.empty((capacity, n))
    cross_section = np.empty(capacity, dtype=np.int8)
    n_cross = 0

    # (Copies written as loops, here and below: an array assigned to a slice makes numba
    # compile its shape-mismatch error message, string formatting, a quarter of this kernel's
    # compile time.)
    if n_samples > 0:
        for i in range(n):
            samples[0, i] = y[i]
        n_filled = 1

    # Piece flags: q = [p, flag_1..flag_m], flag_j = 1 on the side g_j >= 0. The vector field
    # reads them, so every stage of a step evaluates one smooth piece (extended a little past
    # its switching point where a step ends there inexactly), and the error estimate never
    # sees a kink. Without location, q = p and the field picks its piece from the state.
    n_p = p.size
    use_flags = locate_switches and n_switches > 0
    q = np.empty(n_p + (n_switches if use_flags else 0))
    for i in range(n_p):
        q[i] = p[i]
    if n_switches > 0:
        g(n, data_pointer(y), n_p, data_pointer(p), data_pointer(g_old))
        if use_flags:
            for j in range(n_switches):
                if frozen[j] >= 0.0:
                    q[n_p + j] = frozen[j]
                else:
                    q[n_p + j] = 1.0 if g_old[j] >= 0.0 else 0.0
    f(n, data_pointer(y), q.size, data_pointer(q), row_pointer(K, 0))
    stats[STAT_RHS_EVALUATIONS] += 1

    t = 0.0
    if h_first > 0.0:
        h = min(h_first, h_max, t_end)
    else:
        h = _initial_step(
            f, q, y, K[0], error_order + 1, rtol, atol, h_max, t_end, y_stage, K[1], n
        )
        stats[STAT_RHS_EVALUATIONS] += 1
    expo = 1.0 / (error_order + 1) - 0.75 * beta
    fac_old = 1e-4
    rejected_last = False
    landing = -1  # index of the switching function this step is cut to land on, or -1
    landed = -1  # the switching function the step begins on (it just landed there), or -1
    landed_next = -1
    new_piece = 0.0  # the flag of landed_next from the next step on
    h_resume = 0.0  # step size to go on with after landing on a switching point
    refresh_fsal = False  # a flag changed at the end of the step: f(y_new) needs its new piece
    status = STATUS_SUCCESS
    attempts = 0
    non_finite = False

    while t < t_end:
        if attempts >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h < 16.0 * _EPS * max(abs(t), 1.0):
            status = STATUS_NON_FINITE if non_finite else STATUS_STEP_UNDERFLOW
            break
        last = False
        if t + h >= t_end * (1.0 - 4.0 * _EPS):
            h = t_end - t
            last = True
        attempts += 1

        # Stages; the last one is f(y_new), the next step's first (FSAL).
        err, evaluations = rk_kernels.attempt(method, f, q, y, h, K, y_stage, y_new, rtol, atol, n)
        stats[STAT_RHS_EVALUATIONS] += evaluations
        if not math.isfinite(_dot(y_new, y_new, n)):
            err = math.inf

        if not math.isfinite(err):
            non_finite = True
            stats[STAT_REJECTED] += 1
            rejected_last = True
            landing = -1
            h *= 0.1
            continue
        fac11 = err**expo if err > 0.0 else 0.0
        if err > 1.0:
            stats[STAT_REJECTED] += 1
            rejected_last = True
            landing = -1
            h = h / min(1.0 / fac_min, fac11 / safety)
            continue

        # Proposed next step size (Hairer's PI controller).
        if landing >= 0:
            h_next = h_resume
        else:
            fac = fac11 / fac_old**beta
            fac = max(1.0 / fac_max, min(1.0 / fac_min, fac / safety))
            h_next = h / fac
            if rejected_last:
                h_next = min(h_next, h)
        dense_ready = False
        time_tol = max(1e-13, 8.0 * _EPS * (abs(t) + abs(h)))

        # Switching points: a step that leaves the piece its flags name is cut to end on the
        # first switching point it crosses; the flag changes there, between steps.
        if use_flags:
            g(n, data_pointer(y_new), q.size, data_pointer(q), data_pointer(g_new))
            if landing >= 0:
                # The step ends on a switching point: the piece from here is the one the flow
                # enters (the field is continuous there, so d g / dt is one on both pieces).
                # It takes effect after the step's samples and crossings, which its dense
                # output gives on the step's own piece.
                slope = _switch_slope(
                    g, q, y_new, K, n_stages, landing, g_new[landing], h, buffer, g_scratch, n
                )
                new_piece = 1.0 if slope > 0.0 else 0.0
                stats[STAT_SWITCHES] += 1
                landed_next = landing
                landing = -1
                refresh_fsal = True
            else:
                first_theta = 2.0
                first_index = -1
                for j in range(n_switches):
                    if frozen[j] >= 0.0 or (g_new[j] >= 0.0) == (q[n_p + j] > 0.5):
                        continue  # a frozen piece, or still on the flagged piece
                    if not dense_ready:
                        stats[STAT_RHS_EVALUATIONS] += rk_kernels.build_dense(
                            method, f, q, F, K, y, y_new, h, y_stage, n
                        )
                        dense_ready = True
                    if j == landed:
                        # The step began on this switching point (rounding puts it on either
                        # side) and ends beyond it: it leaves after an excursion to the
                        # flagged side (a touch, in and out), where g_j turns back, or at once.
                        flagged = q[n_p + j] > 0.5
                        theta = _exit_after_touch(
                            g,
                            q,
                            F,
                            K,
                            y,
                            y_new,
                            j,
                            g_old[j],
                            g_new[j],
                            flagged,
                            n_stages,
                            h,
                            time_tol,
                            buffer,
                            g_scratch,
                            n,
                        )
                    elif (g_old[j] >= 0.0) != (q[n_p + j] > 0.5):
                        theta = 0.0  # the step began beyond the switching point already
                    else:
                        theta = _illinois(
                            1,
                            g,
                            q,
                            F,
                            y,
                            normal,
                            j,
                            g_old[j],
                            g_new[j],
                            0.0,
                            1.0,
                            h,
                            time_tol,
                            buffer,
                            g_scratch,
                            n,
                        )
                    if theta < first_theta:
                        first_theta = theta
                        first_index = j
                if first_index < 0:
                    # A touch inside the step: g_j reaches its surface and turns back between
                    # two ends on the same side. The end derivatives of g_j along the flow
                    # (forward differences) show an extremum toward the surface, found on the
                    # dense output and checked there.
                    for j in range(n_switches):
                        if frozen[j] >= 0.0 or j == landed:
                            continue  # a landed surface: its excursions are seen above
                        positive = q[n_p + j] > 0.5
                        d0 = _switch_slope(g, q, y, K, 0, j, g_old[j], h, buffer, g_scratch, n)
                        d1 = _switch_slope(
                            g, q, y_new, K, n_stages, j, g_new[j], h, buffer, g_scratch, n
                        )
                        toward = -1.0 if positive else 1.0  # the surface, seen in g_j
                        if not (toward * d0 > 0.0 and toward * d1 < 0.0):
                            continue
                        if not dense_ready:
                            stats[STAT_RHS_EVALUATIONS] += rk_kernels.build_dense(
                                method, f, q, F, K, y, y_new, h, y_stage, n
                            )
                            dense_ready = True
                        extremum, value = _dense_extremum(
                            g, q, F, y, j, toward, buffer, g_scratch, n
                        )
                        if (value >= 0.0) == positive:
                            continue
                        theta = _illinois(
                            1,
                            g,
                            q,
                            F,
                            y,
                            normal,
                            j,
                            g_old[j],
                            value,
                            0.0,
                            extremum,
                            h,
                            time_tol,
                            buffer,
                            g_scratch,
                            n,
                        )
                        if theta < first_theta:
                            first_theta = theta
                            first_index = j
                if first_index >= 0:
                    rejected_last = False
                    if first_theta * h <= 4.0 * _EPS * max(abs(t), 1.0):
                        # At the switching point now: change the piece and redo the step.
                        q[n_p + first_index] = 1.0 - q[n_p + first_index]
                        stats[STAT_SWITCHES] += 1
                        f(n, data_pointer(y), q.size, data_pointer(q), row_pointer(K, 0))
                        stats[STAT_RHS_EVALUATIONS] += 1
                        continue
                    h_resume = h_next
                    h = first_theta * h
                    landing = first_index
                    continue

        # Accepted.
        stats[STAT_STEPS] += 1
        t_new = t_end if last else t + h

        if use_section:
            s_old = _dot(normal, y, n)
            s_new = _dot(normal, y_new, n)
            crossed = (s_old < 0.0 < s_new and direction >= 0) or (
                s_old > 0.0 > s_new and direction <= 0
            )
            if (s_new == 0.0 and s_old != 0.0) and (
                direction == 0 or (direction > 0) == (s_old < 0.0)
            ):
                crossed = True
            if crossed:
                if not dense_ready:
                    stats[STAT_RHS_EVALUATIONS] += rk_kernels.build_dense(
                        method, f, q, F, K, y, y_new, h, y_stage, n
                    )
                    dense_ready = True
                if s_new == 0.0:
                    theta = 1.0
                else:
                    theta = _illinois(
                        0,
                        g,
                        q,
                        F,
                        y,
                        normal,
                        0,
                        s_old,
                        s_new,
                        0.0,
                        1.0,
                        h,
                        time_tol,
                        buffer,
                        g_scratch,
                        n,
                    )
                if n_cross == capacity:
                    capacity *= 2
                    cross_t, cross_y, cross_section = _grown(
                        cross_t, cross_y, cross_section, n_cross, capacity
                    )
                _dense_state(F, y, theta, buffer, n)
                cross_t[n_cross] = t + theta * h
                for i in range(n):
                    cross_y[n_cross, i] = buffer[i]
                cross_section[n_cross] = 1 if _dot(side, buffer, n) >= 0.0 else 2
                n_cross += 1
                for i in range(n):  # a crossing of dx_i/dt = 0 is an extremum of x_i
                    peaks[i] = max(peaks[i], abs(buffer[i]))

        while n_filled < n_samples:
            t_sample = n_filled * sample_dt
            if t_sample > t_new and not last:
                break
            if not dense_ready:
                stats[STAT_RHS_EVALUATIONS] += rk_kernels.build_dense(
                    method, f, q, F, K, y, y_new, h, y_stage, n
                )
                dense_ready = True
            theta = min(1.0, (t_sample - t) / h)
            _dense_state(F, y, theta, samples[n_filled], n)
            n_filled += 1

        # Advance.
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            peaks[i] = max(peaks[i], abs(y_new[i]))
            K[0, i] = K[n_stages, i]
        if use_flags:
            for j in range(n_switches):
                g_old[j] = g_new[j]
        if refresh_fsal:
            q[n_p + landed_next] = new_piece
            f(n, data_pointer(y), q.size, data_pointer(q), row_pointer(K, 0))
            stats[STAT_RHS_EVALUATIONS] += 1
            refresh_fsal = False
        fac_old = max(err, 1e-4)
        rejected_last = False
        landed = landed_next
        landed_next = -1
        h = min(h_next, h_max)

    stats[STAT_CROSSINGS] = n_cross
    return CompiledTrajectory(
        status,
        t,
        y,
        samples,
        n_filled,
        cross_t[:n_cross].copy(),
        cross_y[:n_cross].copy(),
        cross_section[:n_cross].copy(),
        stats,
        h,
        peaks,
    )


@njit(cache=True, error_model="numpy")
def integrate_rows(f, g, p, states, first_steps, t_end, control, recording, switching):
    """:func:`integrate_compiled` from each row of ``states`` (m, n), with its own first step
    ``first_steps[row]`` (0: Hairer's), in one call (no samples: ``recording.n_samples`` is 0).
    Returns per row the status, ``t_final``, ``y_final``, ``last_step``, ``peaks`` and
    ``stats``, and the crossings of every row in one list: row ``k``'s are entries
    ``offsets[k]`` to ``offsets[k + 1]`` of ``crossing_t``, ``crossing_y`` and
    ``crossing_section``."""
    m, n = states.shape
    status = np.empty(m, dtype=np.int64)
    t_final = np.empty(m)
    y_final = np.empty((m, n))
    last_step = np.empty(m)
    peaks = np.empty((m, n))
    stats = np.empty((m, N_STATS), dtype=np.int64)
    offsets = np.zeros(m + 1, dtype=np.int64)
    capacity = 64 * max(m, 1)
    cross_t = np.empty(capacity)
    cross_y = np.empty((capacity, n))
    cross_section = np.empty(capacity, dtype=np.int8)
    for row in range(m):
        row_control = StepControl(
            control.method,
            control.error_order,
            control.beta,
            control.fac_min,
            control.fac_max,
            control.safety,
            control.rtol,
            control.atol,
            first_steps[row],
            control.max_step,
            control.max_steps,
        )
        raw = integrate_compiled(f, g, p, states[row], t_end, row_control, recording, switching)
        status[row] = raw.status
        t_final[row] = raw.t_final
        last_step[row] = raw.last_step
        for i in range(n):
            y_final[row, i] = raw.y_final[i]
            peaks[row, i] = raw.peaks[i]
        for i in range(N_STATS):
            stats[row, i] = raw.stats[i]
        begin = offsets[row]
        count = raw.crossing_t.size
        if begin + count > capacity:
            while begin + count > capacity:
                capacity *= 2
            cross_t, cross_y, cross_section = _grown(
                cross_t, cross_y, cross_section, begin, capacity
            )
        for k in range(count):
            cross_t[begin + k] = raw.crossing_t[k]
            cross_section[begin + k] = raw.crossing_section[k]
            for i in range(n):
                cross_y[begin + k, i] = raw.crossing_y[k, i]
        offsets[row + 1] = begin + count
    total = offsets[m]
    return (
        status,
        t_final,
        y_final,
        last_step,
        peaks,
        stats,
        offsets,
        cross_t[:total].copy(),
        cross_y[:total].copy(),
        cross_section[:total].copy(),
    )
