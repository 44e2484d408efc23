// Layout stage: preload solve, span tensions, modes and feasibility errors.
#include "beltcore/geometry/layout.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "beltcore/common/error.hpp"
#include "beltcore/geometry/string_modes.hpp"
#include "test_specs.hpp"

namespace beltcore {
namespace {

constexpr double kPitch = 9.525e-3;

// Two equal 30-tooth pulleys: path = 2 D + z p, so D follows from the tooth count. A
// string belt (no bending stiffness) unless `bending` (the paper's hinge stiffness).
ModelSpec equal_pair(int belt_teeth, double distance, bool bending = false) {
  ModelSpec spec;
  spec.belt = testing::paper_belt(belt_teeth);
  if (!bending) spec.belt.bending_stiffness_n_m_per_rad = 0.0;
  spec.pulleys = {testing::toothed("a", 30, 0.0, 0.0), testing::toothed("b", 30, distance, 0.0)};
  spec.pulleys[0].drive_speed_rad_per_s = 100.0;
  spec.contact = testing::default_contact();
  spec.simulation = testing::default_simulation();
  return spec;
}

std::string error_of(const ModelSpec& spec) {
  try {
    analyze_layout(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Without adjustment the tension follows from geometry: EA (L - N p) / (N p).
TEST(Layout, GeometricTension) {
  const double D = 0.3;
  const ModelSpec spec = equal_pair(90, D);
  const LayoutReport r = analyze_layout(spec);
  const double belt = 90 * kPitch, path = 2 * D + 30 * kPitch;
  EXPECT_NEAR(r.path_length_m, path, 1e-14);
  EXPECT_NEAR(r.preload_tension_n, 4e5 * (path - belt) / belt, 1e-7);
  // Unloaded and frictionless: uniform span tension.
  EXPECT_NEAR(r.spans[0].tension_n, r.preload_tension_n, 1e-9);
  EXPECT_NEAR(r.spans[1].tension_n, r.preload_tension_n, 1e-9);
  // Both pulleys carry 15 teeth; meshing frequency z n / 60 = v / p.
  EXPECT_NEAR(*r.pulleys[1].teeth_in_mesh, 15.0, 1e-12);
  const double v = 100.0 * 30 * kPitch / (2 * M_PI);
  EXPECT_NEAR(r.belt_speed_m_per_s, v, 1e-12);
  EXPECT_NEAR(r.meshing_frequency_hz, 30 * 100.0 / (2 * M_PI), 1e-9);
  EXPECT_NEAR(r.spans[0].frequencies_hz[0], string_frequency_hz(1, D, r.preload_tension_n, 0.12),
              1e-9);
  EXPECT_NEAR(r.spans[0].frequencies_moving_hz[1],
              2 * string_frequency_hz(1, D, r.preload_tension_n, 0.12) *
                  (1 - v * v * 0.12 / r.preload_tension_n),
              1e-9);
  // Hub load of two parallel spans at tension T: 2 T.
  EXPECT_NEAR(r.pulleys[0].hub_load_n, 2 * r.preload_tension_n, 1e-8);
}

// A belt with bending stiffness EI leaves each pulley along the elastica and takes
// dL = lambda^3 / (12 R^2) (1 + 3 lambda^2 / (80 R^2)) more belt than the string at each
// of the four arrivals and departures (lambda^2 = EI / T; the series of the exact form
// the layout stage uses, to within (lambda / R)^6 / 3584 of the leading term): the
// static tension solves EA (2 D + z p + 4 dL(T) - N p) / (N p) = T.
TEST(Layout, BendingStiffnessTakesBeltAtEachDeparture) {
  // A belt that bends along its length (the land-resolved model) takes the elastica's.
  const double D = (90 * kPitch * (1 + 150.0 / 4e5) - 30 * kPitch) / 2;  // 150 N as a string
  ModelSpec spec = equal_pair(90, D, true);
  spec.belt.model = BeltModelKind::kLand;
  const double ei = spec.belt.bending_stiffness_n_m_per_rad * kPitch;  // 9.44e-3 N m^2
  const double belt = 90 * kPitch, R = 30 * kPitch / (2 * M_PI);
  auto excess = [&](double T) {
    const double lambda = std::sqrt(ei / T), x = lambda / R;
    const double dL = lambda * x * x / 12.0 * (1.0 + 3.0 * x * x / 80.0);
    return 4e5 * (2 * D + 30 * kPitch + 4.0 * dL - belt) / belt - T;
  };
  double lo = 1.0, hi = 1e5;
  for (int it = 0; it < 200; ++it) ((excess(0.5 * (lo + hi)) > 0.0) ? lo : hi) = 0.5 * (lo + hi);
  const LayoutReport r = analyze_layout(spec);
  EXPECT_NEAR(r.preload_tension_n, 0.5 * (lo + hi), 1e-6 * r.preload_tension_n);
  // Against the string's 150 N: the bending's share, 4 dL EA / (N p), about +29 N.
  const double string = 4e5 * (2 * D + 30 * kPitch - belt) / belt;
  EXPECT_NEAR(string, 150.0, 1e-9);
  EXPECT_GT(r.preload_tension_n - string, 25.0);
  RecordProperty("string_n", std::to_string(string));
  RecordProperty("bending_n", std::to_string(r.preload_tension_n));
}

// The hinge chain's departure: as its links shrink against the decay length lambda at
// a fixed EI, the mean over its phase tends to the elastica's (the free chain's
// linearised angles leave about 0.5 % at lambda / R = 0.29); at the paper's pitch
// (p / lambda = 1.7 at 300 N on 22 teeth) it takes less belt, and how much depends on
// the phase: tests/python/test_tension.py checks it against an exact shooting solution.
TEST(Layout, HingeChainDepartureTendsToTheElastica) {
  const double ei = 9.44e-3, R = 22 * kPitch / (2 * M_PI);
  for (double T : {100.0, 300.0}) {
    const double lambda = std::sqrt(ei / T);
    const double elastica = elastica_departure_length(R, 2.0 * std::asin(lambda / (2.0 * R)));
    for (double fraction : {1.0 / 16, 1.0 / 64}) {
      EXPECT_NEAR(chain_departure_length(R, fraction * lambda, ei, T), elastica, 0.01 * elastica)
          << T << " N, p = " << fraction << " lambda";
    }
    // The paper's pitch: 0.77 of the elastica's at 300 N, 0.90 at 100 N.
    const double chain = chain_departure_length(R, kPitch, ei, T);
    EXPECT_NEAR(chain / elastica, T == 300.0 ? 0.77 : 0.90, 0.01) << T << " N";
  }
}

// Preload on a slide along the centre line: D* = (N p (1 + T/EA) - z p) / 2, exact.
TEST(Layout, PreloadSolveOnSlide) {
  ModelSpec spec = equal_pair(90, 0.28);
  spec.pulleys[1].mount = MountKind::kSlide;
  spec.pulleys[1].slide_direction = {1.0, 0.0};
  spec.pulleys[1].slide_travel_m = 0.05;
  spec.preload = {350.0, "b"};
  const LayoutReport r = analyze_layout(spec);
  const double target = 90 * kPitch * (1 + 350.0 / 4e5);
  const double distance = (target - 30 * kPitch) / 2;
  EXPECT_NEAR(r.pulleys[1].center_m.x(), distance, 1e-12);
  EXPECT_NEAR(r.preload_tension_n, 350.0, 1e-6);
  ASSERT_TRUE(r.adjustment.has_value());
  EXPECT_NEAR(r.adjustment->travel, distance - 0.28, 1e-12);
  // Default direction: along the hub load, here the centre line again.
  spec.pulleys[1].slide_direction = {0.0, 0.0};
  EXPECT_NEAR(analyze_layout(spec).pulleys[1].center_m.x(), distance, 1e-12);
}

// A belt whose pitch p holds at a measuring tension T_m is p T_m / EA shorter per pitch
// unstretched, its pulleys' pitch diameters unchanged: the slide's closed form becomes
// D* = (N p (1 + T/EA) / (1 + T_m/EA) - z p) / 2, and fixed there the static tension is T
// again (T - T_m is not: the strain is the path's over the unstretched belt).
TEST(Layout, MeasuringTensionShortensTheUnstretchedBelt) {
  ModelSpec spec = equal_pair(90, 0.28);
  spec.belt.measuring_tension_n = 200.0;
  spec.pulleys[1].mount = MountKind::kSlide;
  spec.pulleys[1].slide_direction = {1.0, 0.0};
  spec.pulleys[1].slide_travel_m = 0.05;
  spec.preload = {350.0, "b"};
  const LayoutReport r = analyze_layout(spec);
  const double target = 90 * kPitch * (1 + 350.0 / 4e5) / (1 + 200.0 / 4e5);
  const double distance = (target - 30 * kPitch) / 2;
  EXPECT_NEAR(r.pulleys[1].center_m.x(), distance, 1e-12);
  EXPECT_NEAR(r.belt_length_m, 90 * kPitch / (1 + 200.0 / 4e5), 1e-15);
  EXPECT_NEAR(r.pulleys[1].path_radius_m, 15 * kPitch / M_PI, 1e-15);
  spec.pulleys[1].mount = MountKind::kFixed;
  spec.pulleys[1].center_m = r.pulleys[1].center_m;
  spec.preload = {0.0, ""};
  EXPECT_NEAR(analyze_layout(spec).preload_tension_n, 350.0, 1e-6);
}

// A bending loss factor eta gives the hinges eta k / (2 pi f), f = v / p the meshing
// frequency: the viscous damping that loses a material of loss factor eta's energy per cycle
// at f. A belt that does not move has no meshing frequency to take it at.
TEST(Layout, BendingLossFactorIsADampingAtTheMeshingFrequency) {
  ModelSpec spec = equal_pair(90, 0.2865, true);
  EXPECT_EQ(analyze_layout(spec).bending_damping_n_m_s_per_rad,
            spec.belt.bending_damping_n_m_s_per_rad);
  spec.belt.bending_damping_n_m_s_per_rad = 0.0;
  spec.belt.bending_loss_factor = 0.2;
  const LayoutReport r = analyze_layout(spec);
  const double f = *spec.pulleys[0].drive_speed_rad_per_s * r.pulleys[0].path_radius_m / kPitch;
  EXPECT_NEAR(r.meshing_frequency_hz, f, 1e-9 * f);
  EXPECT_NEAR(r.bending_damping_n_m_s_per_rad,
              0.2 * spec.belt.bending_stiffness_n_m_per_rad / (2 * M_PI * f), 1e-15);
  EXPECT_NEAR(r.bending_loss_factor_at_meshing, 0.2, 1e-14);
  spec.pulleys[0].drive_speed_rad_per_s = 0.0;
  EXPECT_EQ(error_of(spec),
            "belt.bending_loss_factor: needs a moving belt: it sets the bending damping at the "
            "meshing frequency, here 0 Hz (got 0.2)");
}

// Preload on an eccentric: centre on a circle of radius e round the pivot (x0, 0); the
// solution nearest the nominal centre has D*^2 = x0^2 + e^2 + 2 x0 e cos(phi).
TEST(Layout, PreloadSolveOnEccentric) {
  ModelSpec spec = equal_pair(90, 0.30);
  spec.pulleys[1].mount = MountKind::kEccentric;
  spec.pulleys[1].eccentric_pivot_m = {0.295, 0.0};
  spec.pulleys[1].eccentric_radius_m = 0.01;
  spec.preload = {150.0, "b"};
  const LayoutReport r = analyze_layout(spec);
  EXPECT_NEAR(r.preload_tension_n, 150.0, 1e-6);
  EXPECT_NEAR((r.pulleys[1].center_m - Eigen::Vector2d(0.295, 0.0)).norm(), 0.01, 1e-12);
  // Path of two equal pulleys is 2 D + z p whatever the direction of D.
  const double target = 90 * kPitch * (1 + 150.0 / 4e5);
  EXPECT_NEAR(r.pulleys[1].center_m.norm(), (target - 30 * kPitch) / 2, 1e-12);
  // Both roots +-phi are equally near the nominal (0.3, 0); |y| = e sin(phi).
  const double Dstar = (target - 30 * kPitch) / 2, x0 = 0.295, e = 0.01;
  const double cos_phi = (Dstar * Dstar - x0 * x0 - e * e) / (2 * x0 * e);
  EXPECT_NEAR(std::abs(r.pulleys[1].center_m.y()), e * std::sqrt(1 - cos_phi * cos_phi), 1e-12);
}

// Loaded drive: across the driven pulley the tension rises by Q / R; the length-weighted
// mean stays at the preload.
TEST(Layout, LoadedSpanTensions) {
  ModelSpec spec = equal_pair(90, 0.3);
  spec.pulleys[1].load_torque_n_m = 5.0;
  const LayoutReport r = analyze_layout(spec);
  const double R = 30 * kPitch / (2 * M_PI);
  // Span 0 runs a -> b (arrives on the load: slack), span 1 runs b -> a (tight).
  EXPECT_NEAR(r.spans[1].tension_n - r.spans[0].tension_n, 5.0 / R, 1e-9);
  EXPECT_NEAR(0.5 * (r.spans[0].tension_n + r.spans[1].tension_n), r.preload_tension_n, 1e-9);
  EXPECT_NEAR(r.pulleys[0].load_torque_n_m, -5.0, 1e-12);
}

TEST(Layout, SlackBeltStatesBothLengths) {
  EXPECT_EQ(error_of(equal_pair(100, 0.3)),
            "belt.teeth: the belt (100 x 9.525 mm = 952.5 mm) is longer than the pulley path "
            "(885.75 mm): it would hang slack (got 100)");
}

TEST(Layout, OverlappingPulleys) {
  EXPECT_EQ(error_of(equal_pair(60, 0.08)),
            "pulley[1].center_mm: pulley 'b' overlaps pulley 'a': centre distance must be >= the "
            "sum of their radii, 89.585 mm (got 80 mm)");
}

TEST(Layout, SpanThroughPulley) {
  // A 48-tooth 'a' below two 22-tooth sprockets: the upper span b -> c passes over 'a'
  // at r + 40 mm from its centre, inside its outer radius plus the tooth side.
  ModelSpec spec;
  spec.belt = testing::paper_belt(140);
  spec.pulleys = {testing::toothed("a", 48, 0.0, -0.04), testing::toothed("b", 22, 0.5, 0.0),
                  testing::toothed("c", 22, -0.3, 0.0)};
  spec.pulleys[0].drive_speed_rad_per_s = 100.0;
  spec.contact = testing::default_contact();
  spec.simulation = testing::default_simulation();
  const double R = 48 * kPitch / (2 * M_PI), r = 22 * kPitch / (2 * M_PI);
  const double needed = R - 0.686e-3 + 3.5e-3 + 0.686e-3;  // outer radius + tooth side
  const std::string e = error_of(spec);
  EXPECT_EQ(e,
            "pulley[0].center_mm: the span from 'b' to 'c' cuts through pulley 'a': its pitch "
            "line must pass at least " +
                format_number(needed * 1e3) + " mm from the centre (got " +
                format_number((r + 0.04) * 1e3) + " mm)");
  // Lowered 5 mm, 'a' clears the span.
  spec.pulleys[0].center_m.y() = -0.045;
  spec.belt.teeth = 130;
  EXPECT_EQ(error_of(spec), "no error");
}

TEST(Layout, ClosureError) {
  // The middle sprocket inside the loop, wrapped by the teeth: the belt would have to
  // bend the wrong way round it.
  ModelSpec spec = equal_pair(120, 0.5);
  spec.pulleys.insert(spec.pulleys.begin() + 1, testing::toothed("mid", 20, 0.25, 0.02));
  EXPECT_EQ(error_of(spec).rfind("pulley: the belt does not close round the pulleys in this "
                                 "order and with these sides: signed wraps must sum to 360 deg, "
                                 "they sum to 720 deg (got a ",
                                 0),
            0u)
      << error_of(spec);
}

TEST(Layout, WrapBelowOneDegree) {
  ModelSpec spec = equal_pair(110, 0.4);
  // A back-side idler exactly touching the upper span gives zero wrap.
  const double r_sprocket = 30 * kPitch / (2 * M_PI);
  spec.pulleys.push_back(testing::plain_back("idler", 0.04, 0.2, 0.0));
  spec.pulleys[2].center_m = {0.2, r_sprocket + 0.0013 + 0.02 + 1e-9};
  const std::string e = error_of(spec);
  EXPECT_EQ(e.rfind("pulley[2]: wrap angle on 'idler' must be >= 1 deg (got -", 0), 0u) << e;
}

TEST(Layout, NoPreloadSolutionInRange) {
  ModelSpec spec = equal_pair(90, 0.28);
  spec.pulleys[1].mount = MountKind::kSlide;
  spec.pulleys[1].slide_direction = {1.0, 0.0};
  spec.pulleys[1].slide_travel_m = 0.001;
  spec.preload = {350.0, "b"};
  const std::string e = error_of(spec);
  EXPECT_EQ(e.rfind("preload.tension_n: cannot be reached by moving 'b' on its slide (+-1 mm)", 0),
            0u)
      << e;
}

}  // namespace
}  // namespace beltcore
