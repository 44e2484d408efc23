// Lagrangian-to-Eulerian sampling and harmonic amplitudes against exact answers.
#include "beltcore/sampling/span_probes.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <complex>

#include "beltcore/common/error.hpp"
#include "beltcore/sampling/harmonics.hpp"

namespace beltcore {
namespace {

using cd = std::complex<double>;

// A harmonic signal plus a constant gives its exact amplitude and phase, also when a
// period is not a whole number of samples (733.3 Hz at 20 kHz).
TEST(Harmonics, HarmonicSignalIsExact) {
  const double fs = 20000.0, f = 22.0 * 2000.0 / 60.0;
  std::vector<double> t(1001), x(2 * 1001);
  const cd X1(0.3, -1.2), X2(-2.0, 0.5);
  for (int k = 0; k < 1001; ++k) {
    t[k] = 0.0123 + k / fs;  // absolute times: the phase refers to t = 0
    const cd e = std::polar(1.0, 2.0 * M_PI * f * t[k]);
    x[2 * k] = 5.0 + (X1 * e).real();
    x[2 * k + 1] = -1.0 + (X2 * e).real();
  }
  const auto X = harmonic_amplitudes(t, x.data(), 2, f);
  EXPECT_LT(std::abs(X[0] - X1), 1e-12);
  EXPECT_LT(std::abs(X[1] - X2), 1e-12);
  const HarmonicWindow w = harmonic_window(f, 1001, 1.0 / fs);
  EXPECT_EQ(w.periods, 36);   // 1001 / 20000 s x 733.3 Hz = 36.7
  EXPECT_EQ(w.samples, 982);  // round(36 x 27.27)
}

TEST(Harmonics, UnresolvableFrequenciesAreInputErrors) {
  try {
    harmonic_window(10.0, 101, 1e-4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "acoustics.analysis_frequencies_hz: needs at least one period in the record of "
                 "0.0101 s (raise simulation.record_revolutions) (got 10)");
  }
  try {
    harmonic_window(6000.0, 101, 1e-4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "acoustics.analysis_frequencies_hz: must be below the Nyquist frequency 5000 Hz "
                 "(simulation.sample_rate_hz / 2) (got 6000)");
  }
}

TEST(SpanProbes, PositionsAreCentredEverySpacing) {
  const auto s = probe_positions(0.0105, 0.004);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0], 0.00325, 1e-15);
  EXPECT_NEAR(s[1], 0.00725, 1e-15);
  EXPECT_EQ(probe_positions(0.003, 0.004).size(), 1u);
}

// Verification (acoustics issue, item 5): a chain of rigid elements runs at speed v along
// x through a span [0, L] carrying w(x, t) = A sin(k x - w1 t) + B sin(pi x / L) cos(w2 t)
// on its joints. The probes must recover the Eulerian displacement w(s, t) and the normal
// velocity of the material at the probe, w_t + v w_x, and their complex amplitudes at w1
// and w2, within 0.5 %.
TEST(SpanProbes, RecoverTravellingPlusStandingWave) {
  const double p = 9.525e-3, v = 7.0, L = 0.25;
  const double A = 0.1e-3, k = 2.0 * M_PI / 0.15, f1 = 700.0, B = 0.3e-3, f2 = 150.0;
  const double w1 = 2.0 * M_PI * f1, w2 = 2.0 * M_PI * f2;
  ElementGeometry element;
  element.pitch_m = p;
  element.fulcrum_offset_m = 0.4e-3;
  element.centroid_offset_m = 0.9e-3;
  // Joints from x = -0.3 m to 0.93 m at t = 0, 0.14 m further at the end: the span stays
  // covered, and the open chain's last joint (which would close it on its first element)
  // stays beyond the span.
  const int N = 130;
  const double fs = 20000.0;
  const long S = 401;
  std::vector<double> time(S), state(S * N * 6);
  auto field = [&](double x, double t, double* w, double* rate) {
    const double standing = std::sin(M_PI * x / L), slope = M_PI / L * std::cos(M_PI * x / L);
    *w = A * std::sin(k * x - w1 * t) + B * standing * std::cos(w2 * t);
    const double wt = -A * w1 * std::cos(k * x - w1 * t) - B * standing * w2 * std::sin(w2 * t);
    const double wx = A * k * std::cos(k * x - w1 * t) + B * slope * std::cos(w2 * t);
    *rate = wt + v * wx;  // material derivative
  };
  const Eigen::Vector2d rear_local(-0.5 * p + element.fulcrum_offset_m, -element.centroid_offset_m);
  for (long s = 0; s < S; ++s) {
    const double t = s / fs;
    time[s] = t;
    for (int i = 0; i < N; ++i) {
      // Element i from joint i - 1 (its rear fulcrum) to joint i, material coordinates.
      const double xa = -0.3 + (i - 1) * p + v * t, xb = xa + p;
      double wa, ra, wb, rb;
      field(xa, t, &wa, &ra);
      field(xb, t, &wb, &rb);
      const double theta = std::atan2(wb - wa, p);
      const double omega = (rb - ra) / p / (1.0 + std::pow((wb - wa) / p, 2));
      const Eigen::Rotation2Dd R(theta);
      const Eigen::Vector2d arm = R * (-rear_local);  // rear fulcrum to centre of mass
      const Eigen::Vector2d cm = Eigen::Vector2d(xa, wa) + arm;
      const Eigen::Vector2d vcm =
          Eigen::Vector2d(v, ra) + omega * Eigen::Vector2d(-arm.y(), arm.x());
      double* out = &state[(s * N + i) * 6];
      out[0] = cm.x(), out[1] = cm.y(), out[2] = theta;
      out[3] = vcm.x(), out[4] = vcm.y(), out[5] = omega;
    }
  }
  SpanProbes line;
  line.start_m = Eigen::Vector2d(0.0, 0.0);
  line.end_m = Eigen::Vector2d(L, 0.0);
  line.normal = Eigen::Vector2d(0.0, 1.0);
  line.length_m = L;
  line.position_m = probe_positions(L, 4e-3);
  std::vector<SpanProbes> lines{line};
  sample_lines(lines, element, N, time, state, {f1, f2});
  const SpanProbes& out = lines[0];
  const long P = out.probes();
  ASSERT_EQ(P, 62);
  double worst_w = 0.0, worst_v = 0.0, worst_x1 = 0.0, worst_x2 = 0.0;
  for (long j = 0; j < P; ++j) {
    const double x = out.position_m[j];
    for (long s = 0; s < S; ++s) {
      double w, rate;
      field(x, time[s], &w, &rate);
      worst_w = std::max(worst_w, std::abs(out.displacement_m[s * P + j] - w) / (A + B));
      worst_v = std::max(
          worst_v, std::abs(out.velocity_m_per_s[s * P + j] - rate) / (A * (w1 + v * k) + B * w2));
    }
    // Exact amplitudes: the travelling wave's velocity -A (w1 - v k) cos(w1 t - k x) is
    // Re(X1 e^{i w1 t}) with X1 = -A (w1 - v k) e^{-i k x}; the standing wave's velocity
    // -B sin(pi x/L) w2 sin(w2 t) + B v (pi/L) cos(pi x/L) cos(w2 t).
    const cd X1 = -A * (w1 - v * k) * std::polar(1.0, -k * x);
    const cd X2 = B * cd(v * M_PI / L * std::cos(M_PI * x / L), w2 * std::sin(M_PI * x / L));
    worst_x1 = std::max(worst_x1, std::abs(out.velocity_amplitude_m_per_s[j] - X1) / std::abs(X1));
    worst_x2 = std::max(worst_x2, std::abs(out.velocity_amplitude_m_per_s[P + j] - X2) /
                                      (B * std::hypot(w2, v * M_PI / L)));
  }
  EXPECT_LT(worst_w, 5e-3);
  EXPECT_LT(worst_v, 5e-3);
  EXPECT_LT(worst_x1, 5e-3);
  EXPECT_LT(worst_x2, 5e-3);
  RecordProperty("displacement_error", std::to_string(worst_w));
  RecordProperty("velocity_error", std::to_string(worst_v));
  RecordProperty("amplitude_error_travelling", std::to_string(worst_x1));
  RecordProperty("amplitude_error_standing", std::to_string(worst_x2));
}

}  // namespace
}  // namespace beltcore
