"""The grazing of a second flange strike on the gao2012-v1 preset's symmetric branch: near
84.6 m/s the leading wheelset strikes each flange twice per half period, deep at the first
strike, and the second one leaves the flange (its penetration falls through zero). The
continuation locates it and names it; direct simulations either side bracket it."""

from __future__ import annotations

import numpy as np
import pytest

from bogie import presets, state
from bogie.dynamics.events import GRAZING
from bogie.dynamics.integration import Section, integrate
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.continuation import (
    ContinuationOptions,
    branch_settings,
    periodic_branch_from_speed,
    simulated_cycle,
)

GAO2012 = presets.get("gao2012-v1")
_YW1_TURNS = Section.zero_of(BOGIE.dimension, STATE_INDEX["dyw1"])


def _second_strike_penetration(V: float, x0: np.ndarray, period: float) -> float:
    """yw1 - eta [m] at the lesser of the orbit's two local maxima of yw1 on the positive side
    (exact: at the zeros of dyw1, located on the dense output)."""
    result = integrate(
        BOGIE, GAO2012.to_vector(V), x0, period, section=_YW1_TURNS, rtol=1e-11, atol=1e-14
    )
    yw1 = result.crossings.y[:, STATE_INDEX["yw1"]]
    maxima = np.sort(yw1[yw1 > 0])[::-1]
    return float(maxima[1] - GAO2012.eta)


@pytest.mark.slow
def test_the_leading_wheelsets_second_strike_grazes_near_84_6_m_s() -> None:
    options = ContinuationOptions(
        v_min=84.0, v_max=90.0, max_points=60, from_speed=86.0, toward="down"
    )
    settings = branch_settings(options)
    points = list(periodic_branch_from_speed(GAO2012, options, settings=settings))
    grazing = [q for q in points if q.special is not None and q.special.kind == GRAZING]
    assert len(grazing) == 1
    g = grazing[0]
    special = g.special
    assert special is not None and special.refined and special.precision <= settings.special_tol
    # The leading wheelset (switching function 0), its second strike after the deepest; on the
    # symmetric orbit both flanges graze at once (one is named).
    assert special.switching_function == 0 and special.extremum == "max"
    assert special.switching_name is not None and "wheelset 1" in special.switching_name
    assert special.strike == 2 and special.side in (1, -1)
    assert g.symmetric
    second = [
        s
        for s in g.switching_strikes
        if s.switching_function == 0 and s.extremum == "max" and s.ordinal == 2
    ]
    assert sorted(s.side for s in second) == [-1, 1]  # one on each flange, half a period apart
    assert abs(abs(second[0].phase - second[1].phase) - 0.5) < 1e-3
    assert all(abs(s.value) < 1e-12 for s in second)  # [m^2]: eta^2 is 8.3e-5
    assert g.value == pytest.approx(84.59659, abs=1e-4)
    # The located orbit touches there with zero penetration (exact turning points of yw1, to
    # the integration's accuracy), while its first strike is deep in the flange (0.41 mm).
    assert abs(_second_strike_penetration(g.value, g.state, g.period)) < 1e-9
    deepest = max(s.value for s in g.switching_strikes if s.switching_function == 0)
    assert deepest > (GAO2012.eta + 4e-4) ** 2 - GAO2012.eta**2
    # Past it the branch goes on down to the end of the range.
    assert min(q.value for q in points) < 84.1
    # Direct simulations of the attractor either side: penetrating below, apart above; their
    # linear zero within 1 mm/s of the located speed.
    below, above = 84.59, 84.75
    penetration = []
    for V in (below, above):
        x0, period = simulated_cycle(GAO2012, V, state(yw1=0.012), transient=60.0)
        penetration.append(_second_strike_penetration(V, x0, period))
    assert penetration[0] > 0 > penetration[1]
    zero = below + penetration[0] / (penetration[0] - penetration[1]) * (above - below)
    assert g.value == pytest.approx(zero, abs=1e-3)
