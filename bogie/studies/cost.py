"""What the studies' work costs: the measured constants and the estimates of CPU time that
several studies' cost models (``cost(options, workers)`` in each study's ``study`` module)
share: an integration at a speed, Lyapunov exponents, the section crossings a simulated second
has. The generic interface (:class:`bogie.studies.registry.Cost`, ``CostModel``) is the
registry's."""

from __future__ import annotations

from bogie.dynamics.tableaux import PAIRS
from bogie.studies.options import CHECK_ATOL, CHECK_RTOL, Integration

# What the work costs. Every constant here was measured with bench/bench_cost.py and probes of
# the same requests (the CPU time of the process, on this project's 2-core machines shared
# with other builds, 22 December 2026 from 01:40 UTC, both presets, stationary and hunting
# motion), and checked in its run at 02:25 UTC (its baseline 0.92 to 1.06: as quiet as the
# calibration's), where 593 of its 631 requests took 0.5 to 2 times their estimate.

# The integrator's defaults, at which cpu_seconds_per_second was fitted.
_DEFAULT = Integration.model_fields
STATE_SCALE = 1e-2  # [m] the wheelsets' lateral motion, against which atol weighs beside rtol
# CPU time of a pair against DOP853's at the default tolerances where the error bounds the
# steps (from 50 m/s on): DOPRI5's steps are cheaper (7 stages to 12) but more, 1.7 to 2.1
# times DOP853's time there; in the stiff part (about 1/V), whose steps stability bounds,
# both take the same time (1.0 to 1.1 times, 1 to 20 m/s).
METHOD_COST = {"DOP853": 1.0, "DOP5": 1.85}
# The share of an integration's CPU time that does not scale with the tolerance (the located
# flange kinks, the steps stability bounds at low speed): from rtol 1e-8 to 1e-6 DOP853 took
# 0.75 times the time (0.56 for the steps alone), to 1e-10 1.64 times (1.78), DOPRI5 to 1e-6
# 0.56 times (0.40).
FIXED_SHARE = 0.3
# The hunting motion costs more than the stationary one: some 1.6 ms a simulated second from
# about the presets' critical speeds (85 and 89 m/s) on, 0.2 to 0.4 ms below.
HUNTING_SPEED = 90.0  # [m/s]
VALUE_CPU = 1.3e-7  # [s] one value of sampled output: 0.12 us (14 components), 0.15 us (4)
RENORMALISATION_CPU = 3.5e-4  # [s] one Lyapunov interval's restart and QR: 0.28 to 0.51 ms
# A tangent vector's share: a Lyapunov run with k vectors costs (TANGENT_BASE + k *
# TANGENT_PER_VECTOR) times the trajectory alone (3.4 for one vector, 4.7 for six).
TANGENT_BASE, TANGENT_PER_VECTOR = 3.2, 0.25
# The hunting wavelength of the bogie (its cycles' period is about this over the speed).
HUNTING_WAVELENGTH = 30.0  # [m]: 0.36 s at 85 m/s (reference), 0.38 s at 89 m/s (gao2012)
STATIONARY_POINT_CPU = 1.4e-4  # [s] a point of the root locus: 0.13 to 0.15 ms
HOPF_CPU = 0.05  # [s] the Hopf point and its type: 0.04 to 0.06 s
# A point of a branch of cycles (the Newton iterations on the half-period map, with the
# sensitivities): the geometric mean of the default continuation's 9 ms a point on gao2012
# (490 points, no period doubling) and 33 ms on the reference preset (its switch to the
# doubled cycles at a period doubling takes some 12 to 15 s of its 600 points' 20 s).
CYCLE_POINT_CPU = 17.5e-3  # [s]
# A sweep's refinement: the changes of classification it locates per direction (4.2 to 4.6
# on the reference preset, 2.5 on gao2012 from 60 to 130 m/s), each a bisection; a refined
# speed costs REFINED_SPEED_COST times a grid speed's (where the motion changes it is often
# irregular, its recording extended: 2.1 to 4.3).
REFINED_CHANGES, REFINED_SPEED_COST = 3.5, 3.0
# The values of a sweep record besides its section points (the final state, the amplitudes,
# the classification, the statistics): some 1.2 kB of JSON.
SWEEP_RECORD_VALUES = 45


def tolerance_factor(integrator: Integration) -> float:
    """The CPU time of an integration at the ``integrator``'s tolerances over its time at the
    defaults (rtol 1e-8, atol 1e-12): the steps grow like tol^(-1/(q+1)) for the method's
    error estimate of order q (the step-size controller's rule), tol = rtol + atol /
    STATE_SCALE, but for a FIXED_SHARE."""
    order = PAIRS[integrator.method.upper()].error_order
    tolerance = integrator.rtol + integrator.atol / STATE_SCALE
    default = _DEFAULT["rtol"].default + _DEFAULT["atol"].default / STATE_SCALE
    steps = (tolerance / default) ** (-1.0 / (order + 1))
    return FIXED_SHARE + (1 - FIXED_SHARE) * steps


def cpu_seconds_per_second(speed: float, integrator: Integration | None = None) -> float:
    """Estimated CPU seconds one simulated second of the bogie costs at ``speed`` [m/s], with
    the ``integrator``'s method and tolerances (None: the defaults): the creep forces (about
    1/V) make the motion stiff at low speed, the hunting motion from about HUNTING_SPEED on
    costs a plateau. Fitted (minimax in the log) at the defaults to measurements from 1 to
    300 m/s, both presets, stationary and hunting motion: 0.45 to 2.3 times it, 0.5 to 1.8
    but at 80 m/s, where one preset is stationary from a small disturbance and hunts from a
    large one (0.3 and 1.4 ms a second): no formula in V alone comes closer."""
    method, tolerance = 1.0, 1.0
    if integrator is not None:
        method = METHOD_COST[PAIRS[integrator.method.upper()].name]
        tolerance = tolerance_factor(integrator)
    hunting = 1.6e-3 / (1 + (HUNTING_SPEED / speed) ** 6)
    return tolerance * (6.5e-3 / speed + method * (5e-5 + hunting))


def integration_cpu_seconds(
    speed: float, seconds: float, integrator: Integration | None = None, values: float = 0.0
) -> float:
    """Estimated CPU seconds of ``seconds`` simulated at ``speed`` [m/s], with ``values`` of
    sampled output."""
    return seconds * cpu_seconds_per_second(speed, integrator) + values * VALUE_CPU


def lyapunov_cpu_seconds(
    speed: float,
    integrator: Integration,
    count: int,
    duration: float,
    interval: float,
    check: bool,
) -> float:
    """Estimated CPU seconds of ``count`` Lyapunov exponents over ``duration`` seconds,
    re-orthonormalised every ``interval`` (each a restart of the integration), and with
    ``check`` the two trajectories as well (at their tighter tolerances, both restarted at
    every interval)."""
    tangent = TANGENT_BASE + TANGENT_PER_VECTOR * count
    cpu = integration_cpu_seconds(speed, tangent * duration, integrator)
    cpu += duration / interval * RENORMALISATION_CPU
    if check:
        tolerances = {
            "rtol": min(integrator.rtol, CHECK_RTOL),
            "atol": min(integrator.atol, CHECK_ATOL),
        }
        cpu += 2 * integration_cpu_seconds(
            speed, duration, integrator.model_copy(update=tolerances)
        )
        cpu += 2 * duration / interval * RENORMALISATION_CPU
    return cpu


def crossings_per_second(speed: float) -> float:
    """The section crossings (Sigma1 and Sigma2 together) one simulated second has at ``speed``
    [m/s]: two a hunting period, stationary motion too (its decaying oscillation); measured 3.5
    to 7 a second from 60 to 130 m/s."""
    return 2.0 * speed / HUNTING_WAVELENGTH
