"""The attractor at one parameter value: trajectory, section points, classification.

Generic over systems: integrate a transient (discarded), then record the sampled trajectory and
the crossings of a section pair, and classify them as a sweep does (:mod:`classify`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.classify import (
    IRREGULAR,
    PERIODIC,
    Classification,
    ClassifyOptions,
    classify_sections,
)
from bogie.dynamics.integration import (
    Crossings,
    DeprecatedPeaks,
    Outcome,
    Section,
    StepStatistics,
    integrate,
)
from bogie.dynamics.system import System
from bogie.errors import InputError


def amplitude_growth(
    times: NDArray[np.float64], points: NDArray[np.float64], duration: float
) -> float:
    """Largest |point| in the last third of the recording over that in the first third (1 when
    either third has no crossing): far from 1, the motion has not settled yet."""
    if times.size == 0:
        return 1.0
    size = np.max(np.abs(points), axis=1)
    first = size[times <= duration / 3]
    last = size[times >= 2 * duration / 3]
    if first.size == 0 or last.size == 0 or first.max() == 0:
        return 1.0
    return float(last.max() / first.max())


@dataclass(frozen=True)
class AttractorRecord(DeprecatedPeaks, Outcome):
    """The recorded motion: samples ``t`` (m,) from the end of the transient, ``y`` (m, n) all
    components; the crossings with full states; the classification on the components
    ``keep``; ``amplitudes`` (n,); ``status``, ``message`` and ``stats`` (of the
    recording) as in :class:`bogie.dynamics.integration.Outcome`."""

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    crossings: Crossings
    keep: tuple[int, ...]
    classification: Classification
    amplitudes: NDArray[np.float64]
    start_state: NDArray[np.float64]  # after the transient
    final_state: NDArray[np.float64]

    @property
    def period(self) -> float | None:
        """The period [s] of a periodic motion (see :func:`cycle_period`)."""
        return cycle_period(self.crossings, self.classification)


def cycle_period(crossings: Crossings, classification: Classification) -> float | None:
    """The period [s] of a motion classified periodic, from its crossing times: on the section
    crossed more often, with n distinct points per period, the mean time from each crossing to
    the n-th after it. None where the motion is not periodic or no section was crossed more
    than n times."""
    if classification.kind != PERIODIC or classification.points is None:
        return None
    spans: list[NDArray[np.float64]] = []
    for section, n in zip((1, 2), classification.points, strict=True):
        times = crossings.t[crossings.section == section]
        if n > 0 and len(times) > n:
            spans.append(times[n:] - times[:-n])
    if not spans:
        return None
    return float(np.mean(max(spans, key=len)))


def record_attractor(
    system: System,
    p: ArrayLike,
    y0: ArrayLike,
    *,
    transient: float,
    record: float,
    section: Section,
    keep: tuple[int, ...],
    sample_rate: float | None = 1000.0,
    classify: ClassifyOptions | None = None,
    extend: bool = False,
    **options: Any,
) -> AttractorRecord:
    """Integrate ``transient`` seconds (discarded), then ``record`` seconds sampled at
    ``sample_rate`` [Hz] (None: no samples) with the crossings of ``section``; classify the
    section points (components ``keep``; section 2 through the system's symmetry map).
    ``extend``: where the motion is not found periodic but the recording is too short to show
    a period of ``classify.max_period`` points, record on, up to the length that would (from the
    mean time between crossings; at most 16 times ``record``), and classify all of it.
    ``options`` go to :func:`bogie.dynamics.integrate`."""
    if transient < 0 or record <= 0:
        raise InputError(f"need transient >= 0 and record > 0; got {transient}, {record}")
    if system.symmetry is None:
        raise InputError(f"system {system.name!r} has no symmetry map for R(Sigma2)")
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    state = np.array(y0, dtype=np.float64)
    if transient > 0:
        settled = integrate(system, parameters, state, transient, **options)
        if not settled.success:
            width = len(keep)
            empty = Crossings(
                np.zeros(0), np.zeros((0, system.dimension)), np.zeros(0, dtype=np.int8)
            )
            return AttractorRecord(
                t=np.zeros(0),
                y=np.zeros((0, system.dimension)),
                crossings=empty,
                keep=keep,
                classification=classify_sections(
                    np.zeros((0, width)), np.zeros((0, width)), 0.0, classify
                ),
                amplitudes=np.full(system.dimension, np.nan),
                start_state=state,
                final_state=settled.y_final,
                status=settled.status,
                message=f"transient: {settled.message}",
                stats=settled.stats,
            )
        state = settled.y_final
    recorded = integrate(
        system, parameters, state, record, section=section, sample_rate=sample_rate, **options
    )
    crossings, peaks, duration = recorded.crossings, recorded.amplitudes, record
    classification = _classify(system, crossings, peaks, keep, duration, classify)
    settings = classify or ClassifyOptions()
    if extend and recorded.success and classification.kind == IRREGULAR:
        per_crossing = duration / max(int(np.sum(crossings.section == 1)), 1)
        needed = min((settings.min_repeats + 1) * settings.max_period * per_crossing, 16 * record)
        if needed > duration:
            more = integrate(
                system,
                parameters,
                recorded.y_final,
                needed - duration,
                section=section,
                sample_rate=None,
                **options,
            )
            if more.success:
                crossings = Crossings(
                    np.concatenate([crossings.t, more.crossings.t + duration]),
                    np.concatenate([crossings.y, more.crossings.y]),
                    np.concatenate([crossings.section, more.crossings.section]),
                )
                peaks = np.maximum(peaks, more.amplitudes)
                duration = needed
                classification = _classify(system, crossings, peaks, keep, duration, classify)
                stats = _sum(recorded.stats, more.stats)
                recorded = replace(recorded, y_final=more.y_final, stats=stats)
    return AttractorRecord(
        t=recorded.t,
        y=recorded.y,
        crossings=crossings,
        keep=keep,
        classification=classification,
        amplitudes=peaks,
        start_state=state,
        final_state=recorded.y_final,
        **recorded.outcome(),
    )


def _classify(
    system: System,
    crossings: Crossings,
    peaks: NDArray[np.float64],
    keep: tuple[int, ...],
    duration: float,
    options: ClassifyOptions | None,
) -> Classification:
    on1 = crossings.section == 1
    R = np.asarray(system.symmetry)
    columns = list(keep)
    return classify_sections(
        crossings.y[on1][:, columns],
        (crossings.y[~on1] @ R.T)[:, columns],
        peaks[columns],
        options,
        growth=amplitude_growth(crossings.t, crossings.y[:, columns], duration),
        order=crossings.section,
    )


def _sum(a: StepStatistics, b: StepStatistics) -> StepStatistics:
    return StepStatistics(
        *(x + y for x, y in zip(a.as_dict().values(), b.as_dict().values(), strict=True))
    )
