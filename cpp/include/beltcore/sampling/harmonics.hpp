#pragma once
/// Complex amplitudes of sampled signals at given frequencies. A math utility: it knows
/// time series, not the belt.

#include <complex>
#include <vector>

namespace beltcore {

/// The window over which harmonic_amplitudes fits frequency f: the first round(K fs / f)
/// samples, K the largest whole number of periods the record (samples / fs) holds.
struct HarmonicWindow {
  long samples = 0;   ///< samples used (from the first)
  long periods = 0;   ///< K, whole periods of the frequency in the window
  double span_s = 0;  ///< duration of the window (samples / fs), s
};

/// Window for frequency_hz over `samples` uniform samples dt_s apart. Throws InputError
/// (key "acoustics.analysis_frequencies_hz") when the record holds less than one period
/// or the frequency is at or above the Nyquist frequency.
HarmonicWindow harmonic_window(double frequency_hz, long samples, double dt_s);

/// Complex amplitude X of each of `columns` signals at frequency_hz, such that
/// x(t) ~ c + Re(X exp(i 2 pi f t)) (t the absolute sample times): the least-squares fit
/// of a constant, a cosine and a sine over a whole number of periods (harmonic_window).
/// A harmonic signal plus a constant gives its exact amplitude and phase; for other
/// signals the fit over whole periods is the Fourier coefficient of the window.
/// `data` is (samples x columns) row-major; returns (columns).
std::vector<std::complex<double>> harmonic_amplitudes(const std::vector<double>& time_s,
                                                      const double* data, long columns,
                                                      double frequency_hz);

}  // namespace beltcore
