// Element mass properties: closed forms against direct numerical integration.
#include "beltcore/geometry/tooth_section.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_specs.hpp"

namespace beltcore {
namespace {

// Midpoint-rule integration of the section (body rectangle + parabolic tooth) on a fine
// grid: the closed forms must agree to the grid's discretisation error.
TEST(ToothSection, MatchesNumericalIntegration) {
  const BeltSpec belt = testing::paper_belt(132);
  const ToothSection s = tooth_section(belt);

  const double p = belt.pitch_m, back = belt.pitch_line_to_back_m,
               pld = belt.pitch_line_differential_m, b = belt.tooth_width_m,
               h = belt.tooth_height_m;
  const int nx = 2000, ny = 2000;
  double area = 0, first = 0, polar = 0;
  const double y0 = -back, y1 = pld + h;
  for (int j = 0; j < ny; ++j) {
    const double y = y0 + (j + 0.5) * (y1 - y0) / ny;
    for (int i = 0; i < nx; ++i) {
      const double x = -p / 2 + (i + 0.5) * p / nx;
      bool inside = y <= pld;
      if (!inside) inside = std::abs(x) <= 0.5 * b * std::sqrt(std::max(0.0, 1 - (y - pld) / h));
      if (!inside) continue;
      const double dA = (p / nx) * ((y1 - y0) / ny);
      area += dA;
      first += y * dA;
      polar += (x * x + y * y) * dA;
    }
  }
  const double centroid = first / area;
  const double polar_c = polar - area * centroid * centroid;
  EXPECT_NEAR(s.area_m2, area, 2e-4 * area);
  EXPECT_NEAR(s.centroid_offset_m, centroid, 2e-4 * std::abs(centroid) + 1e-9);
  EXPECT_NEAR(s.inertia_kg_m2, s.density_kg_per_m3 * belt.width_m * polar_c,
              2e-4 * s.inertia_kg_m2);
}

// Consistency with the belt's mass per length: element mass = rho p exactly.
TEST(ToothSection, MassMatchesMassPerLength) {
  const BeltSpec belt = testing::paper_belt(132);
  const ToothSection s = tooth_section(belt);
  EXPECT_DOUBLE_EQ(s.mass_kg, 0.12 * 9.525e-3);
  EXPECT_NEAR(s.density_kg_per_m3 * s.area_m2 * belt.width_m, s.mass_kg, 1e-15);
  // Body 1.986 mm thick: area 9.525 x 1.986 + (2/3) 3 x 3.5 mm^2.
  EXPECT_NEAR(s.area_m2 * 1e6, 9.525 * 1.986 + 7.0, 1e-9);
  EXPECT_NEAR(s.body_thickness_m * 1e3, 1.986, 1e-12);
}

}  // namespace
}  // namespace beltcore
