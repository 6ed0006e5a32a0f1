"""Power spectra of sampled signals, their peaks, harmonics and broadband content.

Used on a state component sampled uniformly after the transient (view 8 of docs/figures.md): a
periodic attractor has a line spectrum (a base frequency and harmonics; odd harmonics only is a
sign of a symmetric cycle, since ``R: y -> -y`` maps the cycle onto itself shifted by half a
period), a chaotic one a broadband spectrum. Generic: any real signal and sample rate.

Estimates: the windowed periodogram (one segment) or Welch's average of overlapping windowed
segments (``scipy.signal``), one-sided power spectral density [unit^2/Hz]. Peak frequencies are
refined by a parabola through the log-power of the three bins around each maximum.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal as sps

from bogie.errors import InputError

METHODS = ("welch", "periodogram")
BROADBAND_THRESHOLD = 1e-3  # broadband_fraction above which a spectrum is broadband
HARMONIC_BINS = 1.0  # a line within this many frequency bins of n f0 is harmonic n, any n
MAX_HARMONICS = 6  # harmonics named at most: the strongest lines that are harmonics


@dataclass(frozen=True)
class Peak:
    """A spectral peak: refined frequency [Hz], PSD at the maximum, harmonic order or None
    (None for every peak of a broadband spectrum)."""

    frequency: float
    power: float
    harmonic: int | None = None


@dataclass(frozen=True)
class Spectrum:
    """One-sided PSD of a signal, with its lines.

    ``dominant_frequency`` is the frequency of the highest peak (None if no peak), whatever
    the spectrum; ``broadband_fraction`` the share of the power outside the strongest lines
    (:func:`broadband_fraction`): below 1e-4 for periodic motion, about 1e-2 or more for
    chaotic motion; ``broadband`` compares it with ``BROADBAND_THRESHOLD``. Only a line
    spectrum (not broadband) has a ``base_frequency`` (the fundamental of its lines) and
    ``harmonics`` (the orders found, at most ``MAX_HARMONICS``); on a broadband spectrum they
    are None and (), its peaks named by no order: a subharmonic of the highest peak among a
    continuum's local maxima is no fundamental. ``odd_harmonics_only``: whether at least two
    orders were found and all are odd.
    """

    frequency: NDArray[np.float64]
    power: NDArray[np.float64]
    method: str
    resolution: float  # [Hz] bin spacing
    peaks: list[Peak] = field(default_factory=list)
    dominant_frequency: float | None = None
    base_frequency: float | None = None
    harmonics: tuple[int, ...] = ()
    odd_harmonics_only: bool = False
    broadband_fraction: float = 1.0

    @property
    def broadband(self) -> bool:
        return self.broadband_fraction > BROADBAND_THRESHOLD

    def as_dict(self, with_arrays: bool = True) -> dict[str, Any]:
        data: dict[str, Any] = {
            "method": self.method,
            "resolution": self.resolution,
            "peaks": [asdict(p) for p in self.peaks],
            "dominant_frequency": self.dominant_frequency,
            "base_frequency": self.base_frequency,
            "harmonics": list(self.harmonics),
            "odd_harmonics_only": self.odd_harmonics_only,
            "broadband_fraction": self.broadband_fraction,
            "broadband": self.broadband,
        }
        if with_arrays:
            data["frequency"] = self.frequency.tolist()
            data["power"] = self.power.tolist()
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Spectrum:
        """The inverse of :meth:`as_dict` with its arrays (``broadband`` is derived, not read;
        other entries, such as an analysis document's ``component``, are ignored)."""
        return cls(
            frequency=np.asarray(data["frequency"], dtype=np.float64),
            power=np.asarray(data["power"], dtype=np.float64),
            method=data["method"],
            resolution=data["resolution"],
            peaks=[Peak(**peak) for peak in data["peaks"]],
            dominant_frequency=data["dominant_frequency"],
            base_frequency=data["base_frequency"],
            harmonics=tuple(data["harmonics"]),
            odd_harmonics_only=data["odd_harmonics_only"],
            broadband_fraction=data["broadband_fraction"],
        )


def broadband_fraction(
    values: NDArray[np.float64],
    sample_rate: float,
    *,
    lines: int = 10,
    half_width: int = 2,
    window: str = "hann",
) -> float:
    """Share of the power outside the ``lines`` strongest spectral lines.

    Measured on the full-length windowed periodogram (the finest resolution the record allows):
    a line is the ``2 half_width + 1`` bins around a local maximum (the Hann main lobe holds
    all but about 1e-5 of a sinusoid's power). A periodic signal keeps its power in its
    fundamental and a few harmonics: a fraction below 1e-4. Chaotic motion leaves a continuous
    floor: for the bogie's phase-coherent chaos, whose hunting line stays sharp, about 1e-2;
    for noise, near 1. ``BROADBAND_THRESHOLD`` separates the two.
    """
    _, power = sps.periodogram(
        values, fs=sample_rate, window=window, detrend="constant", scaling="density"
    )
    total = float(np.sum(power))
    if total <= 0:
        return 0.0
    maxima, _ = sps.find_peaks(power)
    in_lines = np.zeros(power.size, dtype=bool)
    for k in sorted(maxima, key=lambda m: -power[m])[:lines]:
        in_lines[max(0, k - half_width) : k + half_width + 1] = True
    return float(power[~in_lines].sum() / total)


def _refine(frequency: NDArray[np.float64], log_power: NDArray[np.float64], k: int) -> float:
    """Vertex of the parabola through the log-power at bins k-1, k, k+1."""
    if k <= 0 or k >= log_power.size - 1:
        return float(frequency[k])
    a, b, c = log_power[k - 1], log_power[k], log_power[k + 1]
    denominator = a - 2 * b + c
    offset = 0.5 * (a - c) / denominator if denominator != 0 else 0.0
    return float(frequency[k] + np.clip(offset, -0.5, 0.5) * (frequency[1] - frequency[0]))


def power_spectrum(
    values: ArrayLike,
    sample_rate: float,
    *,
    method: str = "welch",
    segment_seconds: float | None = None,
    window: str = "hann",
    dynamic_range_db: float = 50.0,
    max_peaks: int = 20,
    harmonic_bins: float = HARMONIC_BINS,
    max_harmonics: int = MAX_HARMONICS,
) -> Spectrum:
    """PSD of ``values`` (m,) sampled at ``sample_rate`` [Hz], its peaks and, for a line
    spectrum, its harmonics.

    ``method``: "welch" (segments of ``segment_seconds``, default a quarter of the signal,
    50 % overlap) or "periodogram" (the whole signal, one window). Peaks are the
    ``max_peaks`` highest local maxima within ``dynamic_range_db`` of the highest; the
    dominant frequency is the highest. A broadband spectrum (``broadband_fraction`` above
    ``BROADBAND_THRESHOLD``) names no harmonics. A line spectrum's base frequency ``f0`` is
    the dominant frequency, or the lowest of its subharmonics ``f / m`` that is itself a peak
    (a period-doubled cycle has lines at half its main frequency); a peak is harmonic ``n``
    when ``|f - n f0| <= harmonic_bins`` frequency bins, the same for every ``n`` (a
    tolerance growing with ``n`` would take any peak for a high harmonic). At most
    ``max_harmonics`` are named: the strongest peaks that are harmonics, one per order.
    """
    x = np.asarray(values, dtype=np.float64)
    rate = float(sample_rate)
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(f"sample_rate must be finite and > 0 Hz; got {sample_rate!r}")
    if x.ndim != 1 or x.size < 16:
        raise InputError(f"values must be a 1-D signal of at least 16 samples; got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("values must be finite")
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}; got {method!r}")
    if dynamic_range_db <= 0 or max_peaks < 1 or not harmonic_bins > 0 or max_harmonics < 0:
        raise InputError(
            "need dynamic_range_db > 0, max_peaks >= 1, harmonic_bins > 0, max_harmonics >= 0"
        )

    if method == "welch":
        seconds = segment_seconds if segment_seconds is not None else x.size / rate / 4
        segment = round(seconds * rate)
        if not 16 <= segment <= x.size:
            raise InputError(
                f"segment_seconds must give 16 to {x.size} samples; got {segment} samples"
            )
        frequency, power = sps.welch(
            x, fs=rate, window=window, nperseg=segment, detrend="constant", scaling="density"
        )
    else:
        frequency, power = sps.periodogram(
            x, fs=rate, window=window, detrend="constant", scaling="density"
        )
    frequency = np.asarray(frequency, dtype=np.float64)
    power = np.asarray(power, dtype=np.float64)
    resolution = float(frequency[1] - frequency[0])
    total = float(np.sum(power))
    if total <= 0:
        return Spectrum(frequency, power, method, resolution, broadband_fraction=0.0)

    floor = power.max() * 10 ** (-dynamic_range_db / 10)
    log_power = np.log(np.maximum(power, power.max() * 1e-300))
    found, _ = sps.find_peaks(power, height=floor)
    found = [k for k in found if k > 0]  # no line at DC (the signal is detrended)
    found = sorted(found, key=lambda k: -power[k])[:max_peaks]
    peaks = [Peak(_refine(frequency, log_power, int(k)), float(power[k])) for k in found]
    if not peaks:
        return Spectrum(frequency, power, method, resolution)

    dominant = peaks[0].frequency
    broadband = broadband_fraction(x, rate, window=window)
    by_frequency = sorted(peaks, key=lambda p: p.frequency)
    if broadband > BROADBAND_THRESHOLD:  # no lines to name: no base frequency, no harmonics
        return Spectrum(
            frequency,
            power,
            method,
            resolution,
            peaks=by_frequency,
            dominant_frequency=dominant,
            broadband_fraction=broadband,
        )

    base = dominant
    for m in range(8, 1, -1):  # the lowest subharmonic that is itself a line
        if any(abs(p.frequency - dominant / m) <= resolution for p in peaks):
            base = dominant / m
            break
    base_peak = min(peaks, key=lambda p: abs(p.frequency - base))
    if abs(base_peak.frequency - base) <= resolution:
        base = base_peak.frequency

    tolerance = harmonic_bins * resolution
    orders: dict[int, Peak] = {}  # the strongest line of each order, the strongest orders
    for peak in peaks:  # (strongest first)
        if len(orders) >= max_harmonics:
            break
        order = round(peak.frequency / base)
        if order >= 1 and order not in orders and abs(peak.frequency - order * base) <= tolerance:
            orders[order] = peak
    order_of = {peak: order for order, peak in orders.items()}
    labelled = [Peak(p.frequency, p.power, order_of.get(p)) for p in by_frequency]
    named = tuple(sorted(orders))
    return Spectrum(
        frequency=frequency,
        power=power,
        method=method,
        resolution=resolution,
        peaks=labelled,
        dominant_frequency=dominant,
        base_frequency=float(base),
        harmonics=named,
        odd_harmonics_only=len(named) >= 2 and all(n % 2 == 1 for n in named),
        broadband_fraction=broadband,
    )
