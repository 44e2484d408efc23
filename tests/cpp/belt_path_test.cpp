// Belt path against closed forms.
#include "beltcore/geometry/belt_path.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace beltcore {
namespace {

// Two-pulley open belt, exact: L = 2 sqrt(D^2 - (R - r)^2) + pi (R + r) + 2 (R - r) asin((R -
// r)/D); wraps pi +- 2 asin((R - r)/D). (Not the catalogue approximation 2C + 1.57(D+d) +
// (D-d)^2/4C.)
TEST(BeltPath, TwoPulleyOpenBeltIsExact) {
  const double R = 0.0727, r = 0.0334, D = 0.45;
  // Large pulley first, at the origin; the small one at an angle, to exercise rotation.
  const Eigen::Vector2d c1(0.0, 0.0), c2(D * std::cos(1.1), D * std::sin(1.1));
  const BeltPath path = compute_belt_path({{c1, R, 1}, {c2, r, 1}});
  const double a = std::asin((R - r) / D);
  const double exact =
      2.0 * std::sqrt(D * D - (R - r) * (R - r)) + M_PI * (R + r) + 2.0 * (R - r) * a;
  EXPECT_NEAR(path.length, exact, 1e-14);
  EXPECT_NEAR(path.wrap[0], M_PI + 2.0 * a, 1e-13);
  EXPECT_NEAR(path.wrap[1], M_PI - 2.0 * a, 1e-13);
  EXPECT_NEAR(path.signed_wrap_sum, 2.0 * M_PI, 1e-13);
  for (const PathSpan& s : path.spans) {
    EXPECT_NEAR(s.length, std::sqrt(D * D - (R - r) * (R - r)), 1e-14);
    EXPECT_NEAR((s.end - s.start).norm(), s.length, 1e-14);
    EXPECT_NEAR(s.direction.norm(), 1.0, 1e-15);
    // Tangency: the span is perpendicular to the radius at both ends.
    EXPECT_NEAR((s.start - (s.from == 0 ? c1 : c2)).dot(s.direction), 0.0, 1e-15);
    EXPECT_NEAR((s.end - (s.to == 0 ? c1 : c2)).dot(s.direction), 0.0, 1e-15);
  }
}

// Counter-clockwise running: with the small pulley to the right of the large one the
// lower span runs left to right.
TEST(BeltPath, RunsCounterClockwiseRoundToothedPulleys) {
  const BeltPath path = compute_belt_path({{{0.0, 0.0}, 0.05, 1}, {{0.3, 0.0}, 0.05, 1}});
  EXPECT_NEAR(path.spans[0].direction.x(), 1.0, 1e-15);
  EXPECT_NEAR(path.spans[0].start.y(), -0.05, 1e-15);
  EXPECT_NEAR(path.spans[1].start.y(), 0.05, 1e-15);
}

// Three pulleys: equal sprockets r at (+-a, 0) and a back-side idler rho at (0, y0)
// pressing the upper span down. With sin(alpha) = (r + rho)/D, D = sqrt(a^2 + y0^2), the
// upper spans slope down by gamma = alpha - atan(y0/a): wraps pi + gamma on each sprocket
// and 2 gamma on the idler; length 2a + 2 sqrt(D^2 - (r+rho)^2) + 2 r (pi + gamma) + 2 rho gamma.
TEST(BeltPath, ThreePulleysWithBackSideIdler) {
  const double a = 0.2, r = 0.04, rho = 0.03, y0 = 0.05;
  const BeltPath path =
      compute_belt_path({{{-a, 0.0}, r, 1}, {{a, 0.0}, r, 1}, {{0.0, y0}, rho, -1}});
  const double D = std::hypot(a, y0);
  const double gamma = std::asin((r + rho) / D) - std::atan(y0 / a);
  ASSERT_GT(gamma, 0.0);
  EXPECT_NEAR(path.wrap[0], M_PI + gamma, 1e-13);
  EXPECT_NEAR(path.wrap[1], M_PI + gamma, 1e-13);
  EXPECT_NEAR(path.wrap[2], 2.0 * gamma, 1e-13);
  EXPECT_NEAR(path.signed_wrap_sum, 2.0 * M_PI, 1e-13);
  const double exact = 2.0 * a + 2.0 * std::sqrt(D * D - (r + rho) * (r + rho)) +
                       2.0 * r * (M_PI + gamma) + 2.0 * rho * gamma;
  EXPECT_NEAR(path.length, exact, 1e-14);
  // The idler's tangent points lie on its circle, below its centre (it wraps the back).
  EXPECT_NEAR((path.spans[1].end - Eigen::Vector2d(0.0, y0)).norm(), rho, 1e-15);
  EXPECT_LT(path.spans[1].end.y(), y0);
}

// Signed wraps sum to 2 pi for any simple convex layout, here an irregular five-pulley one.
TEST(BeltPath, SignedWrapsSumToTwoPi) {
  const BeltPath path = compute_belt_path({{{0.0, 0.0}, 0.035, 1},
                                           {{0.25, -0.05}, 0.03, 1},
                                           {{0.30, 0.20}, 0.07, 1},
                                           {{0.12, 0.16}, 0.025, -1},
                                           {{-0.05, 0.25}, 0.04, 1}});
  EXPECT_NEAR(path.signed_wrap_sum, 2.0 * M_PI, 1e-12);
  EXPECT_GT(path.wrap[3], 0.0);
}

// A path listed in clockwise order around sprockets turns the wrong way.
TEST(BeltPath, ClockwiseOrderDoesNotClose) {
  const BeltPath path =
      compute_belt_path({{{0.0, 0.0}, 0.03, 1}, {{-0.3, 0.15}, 0.03, 1}, {{0.0, 0.3}, 0.03, 1}});
  EXPECT_GT(std::abs(path.signed_wrap_sum - 2.0 * M_PI), 1.0);
}

TEST(BeltPath, NoTangentWhenCirclesTooClose) {
  // Cross tangent needs D > r1 + r2.
  EXPECT_THROW(compute_belt_path({{{0.0, 0.0}, 0.05, 1}, {{0.08, 0.0}, 0.05, -1}}), NoTangentError);
}

TEST(BeltPath, PointSegmentDistance) {
  EXPECT_DOUBLE_EQ(point_segment_distance({0.5, 2.0}, {0.0, 0.0}, {1.0, 0.0}), 2.0);
  EXPECT_DOUBLE_EQ(point_segment_distance({4.0, 4.0}, {0.0, 0.0}, {1.0, 0.0}), 5.0);
}

}  // namespace
}  // namespace beltcore
