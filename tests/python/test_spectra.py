"""Spectral scaling: amplitudes of sinusoids and Parseval's theorem, exactly."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from beltcore.spectra import amplitude_spectrum, power_spectral_density, span_spectrum


def test_sinusoid_on_a_bin_shows_its_amplitude():
    fs, n = 20000.0, 2000  # 10 Hz bins
    t = np.arange(n) / fs
    x = 0.7 + 0.25 * np.cos(2 * np.pi * 730.0 * t + 0.4) + 0.05 * np.sin(2 * np.pi * 150.0 * t)
    for window in ("boxcar", "hann"):
        f, a = amplitude_spectrum(x, fs, window=window)
        assert f[73] == 730.0
        assert a[0] == pytest.approx(0.7, rel=1e-12)
        assert a[73] == pytest.approx(0.25, rel=1e-12)
        assert a[15] == pytest.approx(0.05, rel=1e-12)


@pytest.mark.parametrize("n", [1000, 1001])
def test_parseval_holds_for_the_amplitude_spectrum(n):
    x = np.random.default_rng(7).normal(size=(n, 3)) + 0.3
    _, a = amplitude_spectrum(x, 1000.0, window="boxcar")
    # Mean square = DC^2 + sum of (A^2 / 2) over the other bins (Nyquist in full).
    power = a[0] ** 2 + np.sum(a[1:] ** 2, axis=0) / 2
    if n % 2 == 0:
        power += a[-1] ** 2 / 2
    np.testing.assert_allclose(power, np.mean(x**2, axis=0), rtol=1e-12)


def test_welch_density_integrates_to_the_variance():
    # Welch's density integrates to the variance in expectation: white noise of variance
    # 4 over 200 Hann segments, within the estimate's statistical spread (1 %).
    x = 2.0 * np.random.default_rng(3).normal(size=200_000)
    f, psd = power_spectral_density(x, 5000.0, segment_samples=1000)
    assert np.sum(psd) * (f[1] - f[0]) == pytest.approx(np.var(x), rel=0.01)


def test_span_spectrum_averages_the_probes():
    fs, n = 1000.0, 1000
    t = np.arange(n) / fs
    v = np.stack([np.sin(2 * np.pi * 50 * t), 3 * np.sin(2 * np.pi * 50 * t)], axis=1)
    _, per_probe, mean = span_spectrum(v, fs)
    np.testing.assert_allclose(per_probe[50], [1.0, 3.0], rtol=1e-12)
    assert mean[50] == pytest.approx(np.sqrt(5.0), rel=1e-12)


def test_too_short_a_signal_is_an_error():
    with pytest.raises(ValueError, match=r"^signal: needs at least 2 samples along axis 0, got 1$"):
        amplitude_spectrum(np.ones(1), 100.0)


def test_the_report_module_loads_without_scipy_signal():
    # `beltcore run` imports the report module for remove_report alone; scipy.signal, about
    # a second of the run's wall to import, and scipy.fft, about 0.2 s, are loaded only
    # when a spectrum is drawn.
    code = (
        "import sys, beltcore.report; "
        "print([m for m in ('scipy.signal', 'scipy.fft') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
