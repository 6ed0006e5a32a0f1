"""Analysis at one speed on the reference preset: a symmetric cycle and chaotic motion."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydantic import ValidationError

import bogie
from bogie.errors import InputError
from bogie.model.system import STATE_INDEX
from bogie.studies.analyze import Analysis, AnalyzeOptions, analyze
from bogie.studies.figures import analysis_figure
from bogie.studies.sweep import DEFAULT_KEEP

REFERENCE = bogie.presets.get("reference")


def test_symmetric_cycle_has_odd_harmonics_and_a_zero_exponent() -> None:
    # 95 m/s from 12 mm: the symmetric hunting cycle (see the reference sweep).
    options = AnalyzeOptions(speed=95.0, transient=20.0, record=40.0, lyapunov=2, check=True)
    a = analyze(REFERENCE, options)
    assert a.attractor.classification.label == "periodic 1/1, symmetric"
    with pytest.warns(DeprecationWarning, match="Analysis.attractor"):
        assert a.record is a.attractor  # the old name, for one release
    assert a.spectrum is not None and a.spectrum.odd_harmonics_only
    assert a.spectrum.harmonics[:3] == (1, 3, 5) and not a.spectrum.broadband
    # Base frequency: the inverse of the time between Sigma1 crossings.
    period = np.diff(a.attractor.crossings.on(1).t).mean()
    assert a.spectrum.base_frequency == pytest.approx(1.0 / period, rel=2e-3)
    assert a.lyapunov is not None and a.lyapunov_check is not None
    assert abs(a.lyapunov_check.exponents[0]) < 0.05
    assert abs(a.lyapunov.exponents[0]) < 3 * a.lyapunov.error[0] + 0.05
    assert a.lyapunov.exponents[1] < -1.0


def test_chaotic_motion_has_a_positive_exponent_and_a_broadband_spectrum() -> None:
    # 125 m/s from 12 mm: the irregular attractor that coexists with the cycle there.
    options = AnalyzeOptions(speed=125.0, transient=20.0, record=40.0, lyapunov=1, check=True)
    a = analyze(REFERENCE, options)
    assert a.attractor.classification.kind == "irregular"
    assert a.spectrum is not None and a.spectrum.broadband
    # No fundamental among a continuum's maxima: no harmonics named, none labelled; the
    # highest peak is the dominant frequency, in the spectrum's title.
    assert a.spectrum.base_frequency is None and a.spectrum.harmonics == ()
    assert all(p.harmonic is None for p in a.spectrum.peaks)
    highest = max(a.spectrum.peaks, key=lambda p: p.power)
    assert a.spectrum.dominant_frequency == highest.frequency
    figure = analysis_figure(a)
    assert next(t for t in figure.data if t.name == "harmonics").text == ()
    assert f"dominant {highest.frequency:.3f} Hz, broadband" in figure.layout.annotations[4].text
    assert a.lyapunov is not None and a.lyapunov.exponents[0] > 1.0
    assert a.lyapunov_check is not None
    assert a.lyapunov_check.exponents[0] == pytest.approx(a.lyapunov.exponents[0], rel=0.15)


def test_analysis_serialises_and_draws() -> None:
    a = analyze(REFERENCE, AnalyzeOptions(speed=95.0, transient=5.0, record=5.0, lyapunov=1))
    data = json.loads(json.dumps(a.to_dict()))
    assert data["format"] == "bogie.analysis" and data["version"] == 1
    assert len(data["trajectory"]["t"]) == 5001 and set(data["trajectory"]) >= {"yt", "yw1"}
    assert data["spectrum"]["component"] == "yt" and data["lyapunov"]["method"] == "Benettin QR"
    assert len(data["sigma1"]["t"]) == int((a.attractor.crossings.section == 1).sum())
    names = {trace.name for trace in analysis_figure(a).data}
    assert {"trajectory", "yt(t)", "Σ1", "Σ2", "PSD", "peaks"} <= names


def test_an_analysis_document_reads_back_into_the_analysis_it_was_written_from() -> None:
    options = AnalyzeOptions(speed=95.0, transient=2.0, record=3.0, lyapunov=2, check=True)
    a = analyze(REFERENCE, options)
    data = json.loads(json.dumps(a.to_dict()))
    back = Analysis.from_dict(data)
    assert back.to_dict() == data
    assert back.attractor.classification == a.attractor.classification
    assert back.spectrum is not None and a.spectrum is not None
    assert (
        back.spectrum.peaks == a.spectrum.peaks and back.spectrum.harmonics == a.spectrum.harmonics
    )
    assert back.spectrum.base_frequency == a.spectrum.base_frequency
    assert back.lyapunov is not None and a.lyapunov is not None
    assert np.array_equal(back.lyapunov.running, a.lyapunov.running)
    assert back.lyapunov_check is not None and a.lyapunov_check is not None
    assert np.array_equal(back.lyapunov_check.exponents, a.lyapunov_check.exponents)
    # The crossings in time order with their sections, the kept components as computed and
    # the others (which the document does not keep) NaN; so with the samples.
    kept = [STATE_INDEX[name] for name in DEFAULT_KEEP]
    assert np.array_equal(back.attractor.crossings.t, a.attractor.crossings.t)
    assert np.array_equal(back.attractor.crossings.section, a.attractor.crossings.section)
    assert np.array_equal(back.attractor.crossings.y[:, kept], a.attractor.crossings.y[:, kept])
    sampled = [STATE_INDEX[name] for name in a.components]
    assert np.array_equal(back.attractor.y[:, sampled], a.attractor.y[:, sampled])
    others = np.setdiff1d(np.arange(a.attractor.y.shape[1]), sampled)
    assert np.isnan(back.attractor.y[:, others]).all()
    assert np.isnan(back.attractor.final_state).all()
    assert back.attractor.period == pytest.approx(a.attractor.period, rel=1e-12)
    with pytest.raises(InputError, match=r"not a bogie\.analysis version 1"):
        Analysis.from_dict({**data, "format": "bogie.sweep"})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(speed=0.0), "speed"),
        (dict(speed=100.0, components=("nope",)), "components"),
        (dict(speed=100.0, spectrum_component="zz"), "spectrum_component"),
        (dict(speed=100.0, lyapunov=15), "lyapunov"),
        (dict(speed=100.0, record=0.0), "record"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        AnalyzeOptions(**kwargs)


def test_a_bad_bogie_or_start_state_is_refused() -> None:
    options = AnalyzeOptions(speed=100.0, transient=1.0, record=1.0)
    with pytest.raises(InputError, match="BogieParams"):
        analyze({"mw": 1.0}, options)
    with pytest.raises(InputError, match="shape"):
        analyze(REFERENCE, options, np.zeros(3))


def test_the_lyapunov_study_names_the_motion_its_exponents_were_averaged_on() -> None:
    """The Lyapunov study's document classifies the motion after its transient as the
    analysis does from the same start and times (here the reference bogie's symmetric
    hunting at 95 m/s), so that a near-zero largest exponent reads beside "periodic"."""
    from bogie.studies.lyapunov import LyapunovOptions, lyapunov_exponents

    options = LyapunovOptions(speed=95.0, count=1, transient=20.0, duration=30.0)
    document = lyapunov_exponents(REFERENCE, options)
    analysis = analyze(REFERENCE, AnalyzeOptions(speed=95.0, transient=20.0, record=30.0))
    assert document["classification"] == analysis.attractor.classification.as_dict()
    assert document["classification"]["kind"] == "periodic"
    assert document["classification"]["symmetric"] is True
    assert abs(document["lyapunov"]["exponents"][0]) < 0.1
