// Span string modes and paper eq. 1 against closed forms.
#include "beltcore/geometry/string_modes.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace beltcore {
namespace {

// T = 300 N, rho = 0.12 kg/m: c = 50 m/s; l = 0.2 m: f_n = 125 n Hz.
TEST(StringModes, StationaryStringPaperEq2) {
  for (int n = 1; n <= 10; ++n) {
    EXPECT_NEAR(string_frequency_hz(n, 0.2, 300.0, 0.12), 125.0 * n, 1e-11);
  }
}

// Moving string: f_n (1 - v^2/c^2); v = 10 m/s, c = 50 m/s gives the factor 0.96.
TEST(StringModes, AxiallyMovingString) {
  EXPECT_NEAR(moving_string_frequency_hz(1, 0.2, 300.0, 0.12, 10.0), 120.0, 1e-11);
  EXPECT_NEAR(moving_string_frequency_hz(3, 0.2, 300.0, 0.12, 10.0), 360.0, 1e-10);
  EXPECT_EQ(moving_string_frequency_hz(1, 0.2, 300.0, 0.12, 0.0), 125.0);
  EXPECT_EQ(moving_string_frequency_hz(1, 0.2, 300.0, 0.12, 50.0), 0.0);  // critical speed
}

// Inverse of eq. 2, and the sonic tension meter formula T = 4 M W S^2 f^2 1e-9
// (M g/m per mm of width, W mm, S mm, f Hz), the same law in catalogue units.
TEST(StringModes, TensionFromFrequency) {
  EXPECT_NEAR(string_tension_from_frequency(0.2, 125.0, 0.12), 300.0, 1e-10);
  EXPECT_NEAR(string_tension_from_frequency(0.2, 250.0, 0.12, 2), 300.0, 1e-10);
  const double M = 120.0 / 25.0, W = 25.0, S = 200.0, f = 125.0;
  EXPECT_NEAR(4.0 * M * W * S * S * f * f * 1e-9, string_tension_from_frequency(0.2, 125.0, 0.12),
              1e-10);
}

// Paper eq. 1: the closed form z m w sin((pi - h/m)/z) against its series; the
// truncation error of the n-term series is bounded by the next term.
TEST(StringModes, ImpactVelocityClosedFormMatchesSeries) {
  const double p = 9.525e-3, h = 6.525e-3, w = 2000.0 * M_PI / 30.0;
  for (int z : {18, 22, 48}) {
    const double v = impact_velocity_m_per_s(z, p, h, w);
    const double m = p / M_PI, a = M_PI - h / m;
    const double z2 = double(z) * z;
    const double t2 = std::pow(a, 3) * m * w / (6 * z2);
    const double t3 = std::pow(a, 5) * m * w / (120 * z2 * z2);
    const double t4 = std::pow(a, 7) * m * w / (5040 * z2 * z2 * z2);
    EXPECT_NEAR(impact_velocity_series_m_per_s(z, p, h, w, 1), v, 1.01 * t2);
    EXPECT_NEAR(impact_velocity_series_m_per_s(z, p, h, w, 2), v, 1.01 * t3);
    EXPECT_NEAR(impact_velocity_series_m_per_s(z, p, h, w, 3), v, 1.01 * t4);
  }
  // Paper's first term in its units: (pi/30)(pi - h/m) m n mm/s, n = 2000 r/min.
  const double m_mm = 9.525 / M_PI;
  const double first_mm_per_s = M_PI / 30.0 * (M_PI - 6.525 / m_mm) * m_mm * 2000.0;
  EXPECT_NEAR(impact_velocity_series_m_per_s(22, p, h, w, 1) * 1e3, first_mm_per_s, 1e-9);
}

}  // namespace
}  // namespace beltcore
