#include "beltcore/sampling/harmonics.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "beltcore/common/error.hpp"

namespace beltcore {

HarmonicWindow harmonic_window(double frequency_hz, long samples, double dt_s) {
  const std::string key = "acoustics.analysis_frequencies_hz";
  if (!(frequency_hz > 0.0)) throw InputError(key, "must be > 0", format_number(frequency_hz));
  if (!(frequency_hz < 0.5 / dt_s)) {
    throw InputError(key,
                     "must be below the Nyquist frequency " + format_number(0.5 / dt_s) +
                         " Hz (simulation.sample_rate_hz / 2)",
                     format_number(frequency_hz));
  }
  // Half-open window [t0, t0 + K / f): when K f_s / f is a whole number of samples, the
  // fit is also exactly orthogonal to every other frequency with whole periods in it.
  const double record = dt_s * static_cast<double>(samples);
  HarmonicWindow w;
  w.periods = static_cast<long>(std::floor(record * frequency_hz * (1.0 + 1e-12)));
  if (w.periods < 1) {
    throw InputError(key,
                     "needs at least one period in the record of " + format_number(record) +
                         " s (raise simulation.record_revolutions)",
                     format_number(frequency_hz));
  }
  const double per_period = 1.0 / (frequency_hz * dt_s);
  w.samples = std::min(samples, std::lround(static_cast<double>(w.periods) * per_period));
  w.span_s = dt_s * static_cast<double>(w.samples);
  return w;
}

std::vector<std::complex<double>> harmonic_amplitudes(const std::vector<double>& time_s,
                                                      const double* data, long columns,
                                                      double frequency_hz) {
  const long samples = static_cast<long>(time_s.size());
  BELTCORE_DEMAND(samples >= 2, "harmonic_amplitudes needs at least two samples");
  const double dt = (time_s.back() - time_s.front()) / static_cast<double>(samples - 1);
  const HarmonicWindow w = harmonic_window(frequency_hz, samples, dt);
  // Normal equations of the fit x = c + a cos(wt) + b sin(wt), with the phase taken from
  // the window's start (well conditioned), then turned to absolute time.
  const double omega = 2.0 * M_PI * frequency_hz;
  const double t0 = time_s.front();
  Eigen::MatrixXd basis(w.samples, 3);
  for (long k = 0; k < w.samples; ++k) {
    const double phase = omega * (time_s[k] - t0);
    basis(k, 0) = 1.0;
    basis(k, 1) = std::cos(phase);
    basis(k, 2) = std::sin(phase);
  }
  const Eigen::Matrix3d normal = basis.transpose() * basis;
  const Eigen::LDLT<Eigen::Matrix3d> solver(normal);
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> x(
      data, w.samples, columns);
  const Eigen::MatrixXd coefficients = solver.solve(basis.transpose() * x);
  // a cos + b sin = Re((a - i b) e^{i w (t - t0)}) = Re(X e^{i w t}), X = (a - i b) e^{-i w t0}.
  const std::complex<double> shift = std::polar(1.0, -omega * t0);
  std::vector<std::complex<double>> out(columns);
  for (long c = 0; c < columns; ++c) {
    out[c] = std::complex<double>(coefficients(1, c), -coefficients(2, c)) * shift;
  }
  return out;
}

}  // namespace beltcore
