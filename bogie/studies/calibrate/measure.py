"""The quantities computed on the model: the bifurcation values, on the branch from the Hopf
point and beyond D (:func:`model_quantities`); the motion's (:func:`motion_quantities`)."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from bogie.dynamics.branching import pitchfork_curvature, switch_at
from bogie.dynamics.events import GRAZING, SYMMETRY_BREAKING
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import Start, follow_branch, start_from_guess
from bogie.errors import BogieError, InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.branches import is_critical_fold, max_abs_yw1
from bogie.studies.calibrate.options import CalibrationOptions
from bogie.studies.calibrate.quantities import (
    ASYMMETRIC_END,
    ASYMMETRIC_WINDOW,
    KIND_MARGIN,
    STABLE_SYMMETRIC_ENDS,
    SYMMETRY_MARGIN,
    Target,
    UnreachableError,
)
from bogie.studies.continuation import (
    STATE_SCALE,
    ContinuationOptions,
    branch_settings,
    start_from_hopf,
)
from bogie.studies.motion_targets import (
    ATTRACTOR,
    LYAPUNOV,
    PATH_ENDS,
    attractor_classes,
    group,
    lyapunov_exponents,
    mean_and_spread,
    path_end,
    path_key,
    spectrum_key,
)
from bogie.studies.simulate import SECTIONS
from bogie.studies.stationary import StationaryOptions, hopf_point, hopf_type

_FOLD = ("fold_speed", "fold_period", "fold_amplitude")
_GRAZING = ("grazing_speed", "grazing_period", "grazing_amplitude")
_BRANCH_POINT = ("branch_point_speed", "branch_point_period", "branch_point_amplitude")
_CURVATURE = {"branch_point_curvature", "branch_point_criticality"}
# Beyond D, on the asymmetric cycles born there.
_ASYMMETRIC = {ASYMMETRIC_END, ASYMMETRIC_WINDOW}
_BEYOND_D = {*_CURVATURE, *_ASYMMETRIC}
# The most points followed on that branch in search of V_E (the branch may also leave the
# speed range first).
ASYMMETRIC_POINTS = 300
# The symmetry_margin is read on the stable symmetric cycles up to this fraction below V_D
# (their half-period multiplier goes to -1 at D itself).
MARGIN_GAP = 0.01
# The points of the asymmetric branch the curvature is fitted over (see pitchfork_curvature).
CURVATURE_POINTS = 4


# The speeds searched where a caller names none: a calibration's.
_SPEEDS = CalibrationOptions.model_fields


def model_quantities(
    params: BogieParams,
    targets: Sequence[str | Target],
    v_min: float = _SPEEDS["v_min"].default,
    v_max: float = _SPEEDS["v_max"].default,
) -> dict[str, Any]:
    """The bifurcation values of the model with ``params`` that ``targets`` ask for (quantity
    names, or :class:`Target` for base frequencies), keyed by :attr:`Target.key`, searching
    the speeds ``[v_min, v_max]``. ``hopf_type`` adds ``hopf_cycle_offset`` [m/s]: V - V_A of
    the cycle of 0.1 mm; the branch point's quantities add ``branch_point_kind``, and a
    branch_point_kind target ``branch_point_kind_lead`` (see :func:`_kind_lead`). Raises
    :class:`UnreachableError` naming a quantity the model does not have there; the
    continuation stops as soon as it has them all."""
    wanted = [t if isinstance(t, Target) else _named(t) for t in targets]
    names = {t.quantity for t in wanted}
    try:
        hopf = hopf_point(params, StationaryOptions(v_min=v_min, v_max=v_max))
    except BogieError as exc:
        raise UnreachableError("hopf_speed", str(exc)) from None
    found: dict[str, Any] = {"hopf_speed": hopf.value, "hopf_frequency": hopf.frequency_hz}
    if "hopf_type" in names:
        try:
            direction = hopf_type(params, hopf)
        except BogieError as exc:  # (its small cycle not found: beside a double Hopf point)
            raise UnreachableError("hopf_type", f"the type test of A failed: {exc}") from None
        found["hopf_type"] = direction.kind
        found["hopf_cycle_offset"] = direction.cycle_slope * 1e-4
    speeds = sorted(t.speed for t in wanted if t.speed is not None)
    kind = next((str(t.value) for t in wanted if t.quantity == "branch_point_kind"), None)
    if names & {*_FOLD, *_GRAZING, *_BRANCH_POINT, *_BEYOND_D, SYMMETRY_MARGIN} or speeds or kind:
        found.update(_branch_quantities(params, hopf, names, speeds, kind, v_min, v_max))
    keys = [t.key for t in wanted]
    if "hopf_type" in names:
        keys.append("hopf_cycle_offset")
    if names & {*_BRANCH_POINT, "branch_point_kind", *_BEYOND_D, SYMMETRY_MARGIN}:
        keys.append("branch_point_kind")
    if names & _BEYOND_D:
        keys += sorted(_CURVATURE)
    if names & _ASYMMETRIC:  # (the window's ends with it)
        keys += ["branch_point_speed", *sorted(_ASYMMETRIC), f"{ASYMMETRIC_END}_kind"]
    if kind:
        keys.append("branch_point_kind_lead")
    return {key: found[key] for key in dict.fromkeys(keys)}


def motion_quantities(
    params: BogieParams, targets: Sequence[Target], v_min: float = _SPEEDS["v_min"].default
) -> dict[str, Any]:
    """The motion targets' quantities of the model with ``params`` (see
    :mod:`bogie.studies.motion_targets`), keyed by :attr:`Target.key`: an attractor's class,
    a hysteresis end with ``<key>_precision`` [m/s], a Lyapunov exponent's mean with
    ``<key>_spread`` [1/s]. Targets sharing a path or trajectories share their computation.
    Raises :class:`UnreachableError` where a down path never turns symmetric."""
    found: dict[str, Any] = {}
    attractors = [t for t in targets if t.quantity == ATTRACTOR]
    for _, on_path in group(attractors, lambda t: path_key(_speed(t), t.motion)):
        classes = attractor_classes(params, [_speed(t) for t in on_path], on_path[0].motion)
        found.update({t.key: classes[_speed(t)] for t in on_path})
    for target in (t for t in targets if t.quantity in PATH_ENDS):
        try:
            end, precision = path_end(params, target.quantity, _speed(target), target.motion, v_min)
        except LookupError as exc:
            raise UnreachableError(target.key, str(exc)) from None
        found.update({target.key: end, f"{target.key}_precision": precision})
    spectra = [t for t in targets if t.quantity == LYAPUNOV]
    for _, sharing in group(spectra, lambda t: spectrum_key(_speed(t), t.motion)):
        count = max(t.motion.exponent for t in sharing)
        exponents = lyapunov_exponents(params, _speed(sharing[0]), sharing[0].motion, count)
        for target in sharing:
            mean, spread = mean_and_spread([e[target.motion.exponent - 1] for e in exponents])
            found.update({target.key: mean, f"{target.key}_spread": spread})
    return found


def _speed(target: Target) -> float:
    assert target.speed is not None
    return float(target.speed)


def _named(quantity: str) -> Target:
    if quantity == "base_frequency":
        raise InputError("base_frequency needs its speed: ask with a Target")
    value = {
        "hopf_type": "subcritical",
        "branch_point_kind": SYMMETRY_BREAKING,
        "branch_point_criticality": "subcritical",
    }
    return Target(quantity, value.get(quantity, 1.0))


def _branch_quantities(
    params: BogieParams,
    hopf: Any,
    names: set[str],
    speeds: list[float],
    kind: str | None,
    v_min: float,
    v_max: float,
) -> dict[str, Any]:
    """C, G, D and the base frequencies from the branch from the Hopf point (branch 0); with
    ``kind`` (a branch_point_kind target) the branch goes on past D as far as the test needs."""
    # The branch as the continuation follows it by default, in the calibration's speeds.
    branch = ContinuationOptions(v_min=v_min, v_max=v_max)
    settings = branch_settings(branch)
    need_d = bool(names & {*_BRANCH_POINT, *_BEYOND_D, SYMMETRY_MARGIN}) or kind is not None
    need_c = bool(names & set(_FOLD)) or need_d or bool(speeds)
    need_g = bool(names & set(_GRAZING))
    margins: list[tuple[float, float]] = []  # (speed, 1 + half multiplier) from C to D
    start: Start | None = None
    fold: OrbitPoint | None = None
    graze: OrbitPoint | None = None  # where the cycles first touch a flange: G
    end: OrbitPoint | None = None  # where the stable symmetric cycles end: D
    lead: float | None = None  # the kind test's signed distance (see _kind_lead)
    previous: OrbitPoint | None = None
    frequencies: dict[float, float] = {}
    reason = "the branch leaves the speed range"
    try:
        start = start_from_hopf(params, branch, hopf=hopf, settings=settings)
        for point in follow_branch(start, settings, section=SECTIONS):
            if graze is None and point.special is not None and point.special.kind == GRAZING:
                graze = point
            if fold is None:
                fold = point if is_critical_fold(point) else None
            elif previous is not None:
                for speed in speeds:  # the symmetric cycles from C on (stable up to D)
                    if speed not in frequencies and min(
                        previous.value, point.value
                    ) <= speed <= max(previous.value, point.value):
                        frequencies[speed] = 1.0 / _cycle_at(
                            params, previous, point, speed, settings
                        )
                if end is None and point.stable:
                    margins.append((point.value, _symmetry_margin(point)))
                if end is None and ends_stable_symmetric(point):
                    end = point
                elif end is not None and kind is not None and lead is None:
                    lead = _kind_lead(end, point, kind)
            previous = point
            if (
                (fold is not None or not need_c)
                and (graze is not None or not need_g)
                and (end is not None or not need_d)
                and (kind is None or lead is not None)
                and all(s in frequencies for s in speeds)
            ):
                break
    except BogieError as exc:
        reason = f"the continuation from the Hopf point stopped: {exc}"
    found: dict[str, Any] = {}
    if need_g:
        if graze is None:
            raise UnreachableError(
                "grazing_speed",
                f"the cycles from the Hopf point touch no flange in [{v_min}, {v_max}] m/s "
                f"({reason})",
            )
        found.update(
            grazing_speed=graze.value,
            grazing_period=graze.period,
            grazing_amplitude=max_abs_yw1(params, graze),
        )
    if not need_c:
        return found
    if fold is None:
        raise UnreachableError(
            "fold_speed", f"no fold of cycles C in [{v_min}, {v_max}] m/s ({reason})"
        )
    found.update(
        fold_speed=fold.value, fold_period=fold.period, fold_amplitude=max_abs_yw1(params, fold)
    )
    if need_d:
        if end is None:
            raise UnreachableError(
                "branch_point_speed",
                f"the stable symmetric cycles from C = {fold.value:.4f} "
                f"m/s do not end below {v_max} m/s ({reason})",
            )
        assert end.special is not None
        found.update(
            branch_point_speed=end.value,
            branch_point_period=end.period,
            branch_point_amplitude=max_abs_yw1(params, end),
            branch_point_kind=end.special.kind,
        )
        if kind is not None:
            if lead is None:  # the branch ended first: as if the asked kind came there
                met = end.special.kind == kind
                lead = KIND_MARGIN if met else -(v_max - end.value) / end.value
            found["branch_point_kind_lead"] = lead
        if SYMMETRY_MARGIN in names:
            below = [m for v, m in margins if v < end.value * (1 - MARGIN_GAP)]
            found[SYMMETRY_MARGIN] = float(min(below, default=1.0))
        if names & _BEYOND_D:
            assert start is not None
            found.update(_beyond_d(start, end, settings, names))
    for speed in speeds:
        if speed not in frequencies:
            raise UnreachableError(
                f"base_frequency@{speed:g}",
                f"the branch from the Hopf point has no symmetric cycle at {speed} m/s after C "
                f"({reason})",
            )
        found[f"base_frequency@{speed:g}"] = frequencies[speed]
    return found


def _symmetry_margin(point: OrbitPoint) -> float:
    """1 + the most negative real half-period multiplier of a symmetric cycle (1 if none):
    how far it is from a symmetry-breaking point."""
    half = point.half_multipliers
    if half is None:
        return 1.0
    real = [m.real for m in half if abs(m.imag) < 1e-9 and m.real < 0]
    return 1.0 + min(real, default=0.0)


def _beyond_d(
    first: Start, end: OrbitPoint, settings: OrbitSettings, names: set[str]
) -> dict[str, Any]:
    """The quantities of the asymmetric cycles born at D (``end``, on the branch ``first``
    starts): the branch_point_curvature, the pitchfork's normal-form coefficient over their
    first CURVATURE_POINTS, relative to V_D, per mm^2 of asymmetry (its components in mm,
    mrad, mm/s, mrad/s), with its sign as the criticality; and, where asked, V_E, the first
    loss of their stability (V_D where they are born below D: unstable)."""
    assert end.special is not None
    quantity = "branch_point_curvature" if names & _CURVATURE else min(names & _ASYMMETRIC)
    if end.special.kind != SYMMETRY_BREAKING:
        raise UnreachableError(
            quantity,
            f"the stable symmetric cycles end at "
            f"{end.value:.4f} m/s by {end.special.kind}, not by a "
            "symmetry-breaking point",
        )
    followed = f"the asymmetric cycles born at {end.value:.4f} m/s could not be followed"
    try:
        _, child = switch_at(end, first.shooting, settings)
        points = follow_branch(child, settings, section=SECTIONS)
        branch = list(itertools.islice(points, CURVATURE_POINTS))
        k = pitchfork_curvature(end, branch, child.shooting, CURVATURE_POINTS)
    except (BogieError, np.linalg.LinAlgError) as exc:
        raise UnreachableError(quantity, f"{followed}: {exc}") from None
    scale = first.shooting.scale[: first.shooting.n]
    assert np.all(scale == scale[0])  # (one scale for all components: the asymmetry in it)
    curvature = k * (1e-3 / float(scale[0])) ** 2 / end.value  # per mm^2 of asymmetry
    found: dict[str, Any] = {
        "branch_point_curvature": curvature,
        "branch_point_criticality": "supercritical" if curvature > 0 else "subcritical",
    }
    if names & _ASYMMETRIC:
        try:
            lost = _stability_lost(end, itertools.chain(branch, points)) if curvature > 0 else end
        except UnreachableError:
            raise  # (stable to the end: said as such, not as a failure to follow them)
        except BogieError as exc:
            raise UnreachableError(ASYMMETRIC_END, f"{followed}: {exc}") from None
        assert lost.special is not None
        found[ASYMMETRIC_END] = lost.value
        found[f"{ASYMMETRIC_END}_kind"] = lost.special.kind  # (D's own where subcritical)
        found[ASYMMETRIC_WINDOW] = lost.value - end.value
    return found


def ends_stable_symmetric(point: OrbitPoint) -> bool:
    """Whether the stable symmetric cycles end at ``point`` (past C, D): a special point of
    one of STABLE_SYMMETRIC_ENDS's kinds at which the branch loses its stability."""
    special = point.special
    return special is not None and special.kind in STABLE_SYMMETRIC_ENDS and loses_stability(point)


def loses_stability(point: OrbitPoint) -> bool:
    """A special point where the cycles of its branch turn from stable to unstable."""
    special = point.special
    return special is not None and special.stable_before and not special.stable_after


def _stability_lost(end: OrbitPoint, branch: Iterable[OrbitPoint]) -> OrbitPoint:
    """The first special point on the stable asymmetric ``branch`` born at ``end`` (D) where
    the cycles lose their stability."""
    for point in itertools.islice(branch, ASYMMETRIC_POINTS):
        if loses_stability(point):
            return point
    raise UnreachableError(
        ASYMMETRIC_END,
        f"the asymmetric cycles born at {end.value:.4f} m/s stay stable over "
        f"{ASYMMETRIC_POINTS} points or to the end of the speed range",
    )


def _kind_lead(end: OrbitPoint, point: OrbitPoint, kind: str) -> float | None:
    """The branch_point_kind test at a point after D (None: go on): how far ahead of the
    other kinds, relative to V_D, the asked ``kind`` ends the stable symmetric cycles.
    Positive (at most KIND_MARGIN) when D is of that kind and no other of
    ``STABLE_SYMMETRIC_ENDS`` follows within KIND_MARGIN; negative when another kind ends them
    and the asked one follows."""
    assert end.special is not None
    special = point.special
    distance = (point.value - end.value) / end.value
    if end.special.kind == kind:
        if special is not None and special.kind in STABLE_SYMMETRIC_ENDS and special.kind != kind:
            return min(abs(distance), KIND_MARGIN)
        return KIND_MARGIN if abs(distance) > KIND_MARGIN else None
    if special is not None and special.kind == kind:
        return -abs(distance)
    return None


def _cycle_at(
    params: BogieParams, a: OrbitPoint, b: OrbitPoint, speed: float, settings: OrbitSettings
) -> float:
    """The period [s] of the cycle at ``speed`` between the branch points ``a`` and ``b``,
    corrected at that speed from their interpolation."""
    s = (speed - a.value) / (b.value - a.value) if b.value != a.value else 0.0
    guess = (1 - s) * a.state + s * b.state
    period = (1 - s) * a.period + s * b.period
    start = start_from_guess(
        BOGIE,
        params.to_vector(1.0),
        0,
        guess,
        period,
        speed,
        state_scale=STATE_SCALE,
        settings=settings,
    )
    return float(start.corrected.z[BOGIE.dimension])
