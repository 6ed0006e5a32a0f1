"""Power spectra of signals with known lines."""

from __future__ import annotations

import numpy as np
import pytest

from bogie.dynamics.spectra import power_spectrum
from bogie.errors import InputError

RATE = 1000.0
T = np.arange(0.0, 40.0, 1.0 / RATE)
F0 = 3.896  # Hz, the paper's base frequency of the symmetric cycle at 125 m/s


@pytest.mark.parametrize("method", ["welch", "periodogram"])
def test_single_line_frequency_and_power(method: str) -> None:
    x = 2e-3 * np.sin(2 * np.pi * F0 * T + 0.3)
    s = power_spectrum(x, RATE, method=method)
    assert s.base_frequency == pytest.approx(F0, abs=0.1 * s.resolution)
    assert s.harmonics == (1,)
    assert not s.odd_harmonics_only  # one order says nothing about symmetry
    # Parseval: the PSD integrates to the variance A^2 / 2.
    assert np.sum(s.power) * s.resolution == pytest.approx(2e-6, rel=0.02)
    assert s.broadband_fraction < 0.01


def test_odd_harmonics_of_a_symmetric_cycle() -> None:
    x = (
        np.sin(2 * np.pi * F0 * T)
        + 0.3 * np.sin(6 * np.pi * F0 * T)
        + 0.05 * np.sin(10 * np.pi * F0 * T)
    )
    s = power_spectrum(x, RATE)
    assert s.base_frequency == pytest.approx(F0, abs=0.1 * s.resolution)
    assert s.harmonics == (1, 3, 5) and s.odd_harmonics_only
    assert [p.harmonic for p in s.peaks] == [1, 3, 5]


def test_an_even_harmonic_breaks_odd_only() -> None:
    x = np.sin(2 * np.pi * F0 * T) + 0.2 * np.sin(4 * np.pi * F0 * T + 1.0)
    s = power_spectrum(x, RATE)
    assert s.harmonics == (1, 2) and not s.odd_harmonics_only


def test_period_doubling_puts_the_base_at_the_subharmonic() -> None:
    x = np.sin(2 * np.pi * F0 * T) + 0.05 * np.sin(np.pi * F0 * T)
    s = power_spectrum(x, RATE)
    assert s.base_frequency == pytest.approx(F0 / 2, abs=0.1 * s.resolution)
    assert {1, 2} <= set(s.harmonics)


def test_noise_is_broadband_lines_are_not() -> None:
    noise = np.random.default_rng(0).normal(size=T.size)
    assert power_spectrum(noise, RATE).broadband_fraction > 0.8
    lines = np.sin(2 * np.pi * F0 * T) + 0.1 * np.sin(2 * np.pi * 3 * F0 * T)
    s = power_spectrum(lines, RATE)
    assert s.broadband_fraction < 1e-4 and not s.broadband
    # A sharp line over a weak continuous floor (phase-coherent chaos) is broadband.
    floor = 0.05 * np.random.default_rng(1).normal(size=T.size)  # 0.5 % of the power
    assert power_spectrum(np.sin(2 * np.pi * F0 * T) + floor, RATE).broadband


def test_constant_signal_has_no_lines() -> None:
    s = power_spectrum(np.full(1000, 3.0), RATE)
    assert s.peaks == [] and s.base_frequency is None and s.broadband_fraction == 0.0


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((np.zeros(100), 0.0), {}, "sample_rate"),
        ((np.zeros(8), RATE), {}, "16 samples"),
        ((np.full(100, np.nan), RATE), {}, "finite"),
        ((np.zeros((10, 10)), RATE), {}, "1-D"),
        ((np.zeros(100), RATE), {"method": "fft"}, "method"),
        ((np.zeros(100), RATE), {"segment_seconds": 1.0}, "segment_seconds"),
    ],
)
def test_bad_input(args: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        power_spectrum(*args, **kwargs)
