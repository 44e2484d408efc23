"""Spectra of sampled signals, with their scaling stated and checked (Parseval).

- :func:`amplitude_spectrum`: one-sided amplitude spectrum. A sinusoid of amplitude A
  whose frequency falls on a bin shows A there (the window's coherent gain is divided
  out). With the rectangular window, Parseval holds exactly: the mean square of the
  signal is ``sum(amplitude**2) / 2`` with the 0 Hz (and an even length's Nyquist) bin
  counted in full rather than halved.
- :func:`power_spectral_density`: Welch's one-sided density (scipy.signal.welch), unit
  signal**2 / Hz; its integral over frequency is the signal's variance.
- :func:`span_spectrum`: amplitude spectra of a span's probes and their rms average over
  the span.
"""

from __future__ import annotations

import numpy as np

# scipy.signal takes about a second to import and scipy.fft about 0.2 s, so the functions
# that need them import them themselves: a `beltcore run` that only reads the report's
# names (remove_report) or a worker that never draws a spectrum does not pay for them.


def amplitude_spectrum(
    signal: np.ndarray, sample_rate_hz: float, *, window: str = "hann", axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum along ``axis``: (frequency_hz, amplitude).

    ``window`` is a scipy.signal window name ("boxcar" for none). The mean is kept: the
    0 Hz bin holds it.
    """
    x = np.asarray(signal, dtype=float)
    n = x.shape[axis]
    if n < 2:
        raise ValueError(f"signal: needs at least 2 samples along axis {axis}, got {n}")
    if not sample_rate_hz > 0:
        raise ValueError(f"sample_rate_hz: must be > 0, got {sample_rate_hz}")
    import scipy.fft
    from scipy.signal import get_window

    w = get_window(window, n, fftbins=True)
    shape = [1] * x.ndim
    shape[axis] = n
    spectrum = scipy.fft.rfft(x * w.reshape(shape), axis=axis)
    amplitude = np.abs(spectrum) / w.sum()
    # One-sided: every bin but 0 Hz (and Nyquist for an even length) carries its mirror.
    scale = np.full(amplitude.shape[axis], 2.0)
    scale[0] = 1.0
    if n % 2 == 0:
        scale[-1] = 1.0
    amplitude *= scale.reshape([-1 if k == axis else 1 for k in range(x.ndim)])
    return scipy.fft.rfftfreq(n, 1.0 / sample_rate_hz), amplitude


def power_spectral_density(
    signal: np.ndarray, sample_rate_hz: float, *, segment_samples: int | None = None, axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Welch's one-sided power spectral density (Hann segments, half overlap), unit**2 / Hz."""
    x = np.asarray(signal, dtype=float)
    n = x.shape[axis]
    nperseg = n if segment_samples is None else min(segment_samples, n)
    from scipy.signal import welch

    return welch(x, fs=sample_rate_hz, window="hann", nperseg=nperseg, axis=axis, scaling="density")


def span_spectrum(
    velocity_m_per_s: np.ndarray, sample_rate_hz: float, *, window: str = "hann"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Amplitude spectra of a span's probe velocities (samples, probes), their means
    removed: (frequency_hz, per probe (frequencies, probes), span rms average
    (frequencies))."""
    v = np.asarray(velocity_m_per_s, dtype=float)
    f, a = amplitude_spectrum(v - v.mean(axis=0), sample_rate_hz, window=window, axis=0)
    return f, a, np.sqrt(np.mean(a**2, axis=1))
