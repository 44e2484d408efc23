// The land-resolved belt (BeltModelKind::kLand) beside the paper's chain: a free span rings
// at the tensioned beam's closed-form frequencies and decays at its rates, and a loop at rest
// holds its preload.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "beltcore/dynamics/force_elements.hpp"
#include "beltcore/march/simulate.hpp"
#include "beltcore/model/belt_model.hpp"
#include "beltcore/sampling/span_probes.hpp"
#include "test_specs.hpp"

namespace beltcore {
namespace {

struct BeltCase {
  BeltModelKind model;
  int land_segments;
};

std::string case_name(const ::testing::TestParamInfo<BeltCase>& info) {
  return info.param.model == BeltModelKind::kPaper
             ? std::string("Paper")
             : "Land" + std::to_string(info.param.land_segments);
}

BeltSpec belt_for(const BeltCase& c) {
  BeltSpec belt = testing::paper_belt(100);
  belt.model = c.model;
  belt.land_segments = c.land_segments;
  return belt;
}

using testing::crank_cam;

class BeltModels : public ::testing::TestWithParam<BeltCase> {};

// The mass of one pitch is the belt's mass per length times the pitch, whatever the links.
TEST_P(BeltModels, LinksCarryOnePitchOfBelt) {
  const BeltSpec belt = belt_for(GetParam());
  double mass = 0.0, length = 0.0;
  for (const LinkSection& l : link_sections(belt)) mass += l.mass_kg, length += l.length_m;
  EXPECT_NEAR(mass, belt.mass_per_length_kg_per_m * belt.pitch_m, 1e-15);
  EXPECT_NEAR(length, belt.pitch_m, 1e-15);
}

// An open chain of 40 pitches, straight along x with tension T, its two end points on the
// cord pinned (stiff springs to the ground, free to turn): the lowest five modes are the
// transverse modes of a pinned-pinned beam under tension,
//   f_n = (n / 2 l) sqrt(T / rho) sqrt(1 + EI (n pi / l)^2 / T),
// with rho the mass per length and EI = k_h p the chain's long-wave bending stiffness (the
// paper's hinge k_h once per pitch; the land's EI = k_h (p - b) over the land alone). At 50
// N the bending raises mode 5 by 15 %, so the check sees the bending stiffness.
// A pitch's contact points add up to the paper's element's two land and two back points,
// whatever the resolution, so a pitch seats as deep (link_contact_law); flanks and tips keep
// the law as given.
TEST_P(BeltModels, PitchCarriesTheElementsContactStiffness) {
  const BeltSpec belt = belt_for(GetParam());
  const std::vector<LinkSection> links = link_sections(belt);
  ContactLaw law;
  law.radial_stiffness_n_per_m = 1e6, law.radial_damping_n_s_per_m = 300.0;
  law.back_stiffness_n_per_m = 2e6, law.back_damping_n_s_per_m = 500.0;
  law.flank_stiffness_n_per_m = 5e5, law.stick_damping_n_s_per_m = 100.0;
  const bool land = belt.model == BeltModelKind::kLand;
  double land_k = 0.0, land_c = 0.0, back_k = 0.0, back_c = 0.0;
  for (int s = 0; s < static_cast<int>(links.size()); ++s) {
    const ContactKind seat = land && s > 0 ? ContactKind::kLand : ContactKind::kToothedTeeth;
    const ContactLaw on_land = link_contact_law(law, links, s, seat);
    const ContactLaw on_back = link_contact_law(law, links, s, ContactKind::kBack);
    if (!land || s > 0) land_k += 2.0 * on_land.radial_stiffness_n_per_m;
    if (!land || s > 0) land_c += 2.0 * on_land.radial_damping_n_s_per_m;
    back_k += 2.0 * on_back.back_stiffness_n_per_m;
    back_c += 2.0 * on_back.back_damping_n_s_per_m;
    EXPECT_EQ(on_land.flank_stiffness_n_per_m, 5e5);
    EXPECT_EQ(link_contact_law(law, links, s, ContactKind::kPlainTeeth).back_stiffness_n_per_m,
              2e6);
  }
  EXPECT_NEAR(land_k, 2e6, 1e-6);
  EXPECT_NEAR(land_c, 600.0, 1e-9);
  EXPECT_NEAR(back_k, 4e6, 1e-6);
  EXPECT_NEAR(back_c, 1000.0, 1e-9);
}

// The pinned span of the test below: its system, its state in equilibrium as placed, its
// length (ground to ground), its mass per length and its mass matrix's diagonal.
struct PinnedSpan {
  std::unique_ptr<MultibodySystem> sys;
  std::vector<double> state;
  double span_m = 0.0, rho_kg_per_m = 0.0;
  Eigen::VectorXd mass;
};

PinnedSpan pinned_span(const BeltSpec& belt, int pitches, double T) {
  const std::vector<LinkSection> links = link_sections(belt);
  const std::vector<ElementGeometry> geometry = link_geometries(belt);
  const int L = static_cast<int>(links.size()), count = pitches * L;
  const double k_joint = belt.cord_stiffness_n * L / belt.pitch_m;

  // Bodies along x: link k's rear point at x_k, the joints stretched by T / k_joint.
  std::vector<Body> bodies(count);
  std::vector<double> y;
  double x = T / k_joint;  // after the first pin's stretch
  for (int k = 0; k < count; ++k) {
    const LinkSection& l = links[k % L];
    const ElementGeometry& g = geometry[k % L];
    bodies[k].name = "link" + std::to_string(k);
    bodies[k].mass_kg = l.mass_kg;
    bodies[k].inertia_kg_m2 = l.inertia_kg_m2;
    // Centroid: the link's middle plus its fulcrum offset back, cy above the cord.
    y.insert(y.end(), {x + 0.5 * l.length_m - g.fulcrum_offset_m, l.centroid_offset_m, 0.0});
    x += l.length_m + T / k_joint;
  }
  PinnedSpan out;
  out.span_m = x;  // ground to ground
  std::vector<std::unique_ptr<ForceElement>> elements;
  add_cord_elements(belt, geometry, count, false, elements);
  auto end_point = [&](int k, double side) {
    const ElementGeometry& g = geometry[k % L];
    return Eigen::Vector2d(side * 0.5 * g.pitch_m + g.fulcrum_offset_m, -g.centroid_offset_m);
  };
  elements.push_back(std::make_unique<PointSpringDamper>(
      0, end_point(0, -1.0), -1, Eigen::Vector2d::Zero(), k_joint, 0.0, Eigen::Vector2d(0.0, 0.0)));
  elements.push_back(std::make_unique<PointSpringDamper>(count - 1, end_point(count - 1, 1.0), -1,
                                                         Eigen::Vector2d::Zero(), k_joint, 0.0,
                                                         Eigen::Vector2d(out.span_m, 0.0)));
  out.mass.resize(3 * count);
  out.sys = std::make_unique<MultibodySystem>(bodies, std::move(elements));
  const MultibodySystem& sys = *out.sys;
  const int n = sys.free_count();
  EXPECT_EQ(n, 3 * count);
  out.state.assign(2 * n, 0.0);
  for (int k = 0; k < count; ++k) {
    for (int d = 0; d < 3; ++d) {
      out.state[sys.free_index(k, d)] = y[3 * k + d];
      out.mass[sys.free_index(k, d)] = d < 2 ? bodies[k].mass_kg : bodies[k].inertia_kg_m2;
    }
  }
  out.rho_kg_per_m = belt.mass_per_length_kg_per_m * belt.pitch_m * pitches / out.span_m;
  return out;
}

// The span's stiffness K = -df/dq and damping C = -df/dq' (the residual's dF/dq and dF/dq'
// rows), symmetrised.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> stiffness_and_damping(PinnedSpan& s) {
  const int n = s.sys->free_count();
  s.sys->initialise_modes(0.0, s.state.data());
  std::vector<Eigen::Triplet<double>> triplets;
  std::vector<double> yp(2 * n, 0.0);
  s.sys->jacobian(0.0, 0.0, s.state.data(), yp.data(), triplets);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n), C = Eigen::MatrixXd::Zero(n, n);
  for (const auto& t : triplets) {
    if (t.row() < n) continue;
    if (t.col() < n) {
      K(t.row() - n, t.col()) += t.value();
    } else {
      C(t.row() - n, t.col() - n) += t.value();
    }
  }
  return {0.5 * (K + K.transpose()), 0.5 * (C + C.transpose())};
}

TEST_P(BeltModels, PinnedSpanRingsAtTheTensionedBeamFrequencies) {
  const BeltSpec belt = belt_for(GetParam());
  const double T = 50.0;
  PinnedSpan s = pinned_span(belt, 40, T);
  const int n = s.sys->free_count();
  // In equilibrium as placed (to the rounding of the positions, 1e-16 m on springs of
  // 4e7-1.3e8 N/m).
  std::vector<double> force(n);
  s.sys->initialise_modes(0.0, s.state.data());
  s.sys->generalized_forces(0.0, s.state.data(), force.data());
  for (double f : force) ASSERT_LT(std::abs(f), 1e-6);

  const Eigen::MatrixXd K = stiffness_and_damping(s).first;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eigen(
      K, s.mass.asDiagonal().toDenseMatrix());
  ASSERT_EQ(eigen.info(), Eigen::Success);

  const double span = s.span_m, rho = s.rho_kg_per_m;
  const double EI = belt.bending_stiffness_n_m_per_rad * belt.pitch_m;
  for (int mode = 1; mode <= 5; ++mode) {
    const double k = mode * M_PI / span;
    const double exact = mode / (2.0 * span) * std::sqrt(T / rho) * std::sqrt(1.0 + EI * k * k / T);
    const double f = std::sqrt(eigen.eigenvalues()[mode - 1]) / (2.0 * M_PI);
    EXPECT_NEAR(f / exact, 1.0, 0.02) << "mode " << mode << ": " << f << " Hz against " << exact;
    RecordProperty("mode" + std::to_string(mode) + "_ratio", std::to_string(f / exact));
  }
}

// The same span's modes decay at the Kelvin-Voigt beam's rates: the hinges' damping c_h is,
// over the long wave, a bending damping c_b = c_h p per unit length (as EI = k_h p), so a
// pinned mode sin(k x) of angular frequency w loses
//   zeta = c_b k^4 / (2 rho w)
// of critical (the cord's damping is left out: 0 here). With the paper's 0.05 N mm s/deg at
// 50 N on 40 pitches mode 1 (27 Hz) has 0.31 % and mode 5 (154 Hz) 34 %: the damping grows
// as k^3. A bending loss factor eta (bending_damping_at(), the equivalent viscous
// coefficient at the meshing frequency f) gives the mode at f a hysteretic material's
// zeta = (eta / 2) b, b = EI k^4 / (rho w^2) the bending's share of the mode's stiffness;
// set here at mode 3's frequency (85 Hz, where the paper's damping is a loss factor of 1.5).
// The tolerance, 1 %, is twice the chain's discreteness: a hinge a pitch sees the sine's
// curvature times sinc^2(k p / 2), partly offset by the beaded mass (0.5 % low at mode 5).
TEST_P(BeltModels, PinnedSpanDecaysAtTheKelvinVoigtBeamRates) {
  BeltSpec belt = belt_for(GetParam());
  belt.cord_damping_n_s_per_m = 0.0;
  const double T = 50.0;
  for (const bool loss_factor : {false, true}) {
    PinnedSpan s = pinned_span(belt, 40, T);
    const double span = s.span_m, rho = s.rho_kg_per_m;
    const double EI = belt.bending_stiffness_n_m_per_rad * belt.pitch_m;
    auto wave = [&](int mode) { return mode * M_PI / span; };
    auto omega = [&](int mode) {
      const double k = wave(mode);
      return k * std::sqrt((T + EI * k * k) / rho);
    };
    BeltSpec damped = belt;
    const double eta = 0.2;
    if (loss_factor) {
      damped.bending_damping_n_m_s_per_rad = 0.0;
      damped.bending_loss_factor = eta;
      damped.bending_damping_n_m_s_per_rad = bending_damping_at(damped, omega(3) / (2.0 * M_PI));
      damped.bending_loss_factor = 0.0;
    }
    s = pinned_span(damped, 40, T);
    const auto [K, C] = stiffness_and_damping(s);
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eigen(
        K, s.mass.asDiagonal().toDenseMatrix());
    ASSERT_EQ(eigen.info(), Eigen::Success);
    const double c_b = damped.bending_damping_n_m_s_per_rad * damped.pitch_m;
    for (int mode = 1; mode <= 5; ++mode) {
      const Eigen::VectorXd phi = eigen.eigenvectors().col(mode - 1);  // mass-normalised
      const double w = std::sqrt(eigen.eigenvalues()[mode - 1]);
      const double zeta = phi.dot(C * phi) / (2.0 * w);
      const double k = wave(mode);
      const double exact = c_b * std::pow(k, 4) / (2.0 * rho * omega(mode));
      EXPECT_NEAR(zeta / exact, 1.0, 0.01) << "mode " << mode << ": zeta " << zeta << " against "
                                           << exact << (loss_factor ? " (loss factor)" : "");
      if (loss_factor && mode == 3) {
        const double share = EI * std::pow(k, 4) / (rho * omega(mode) * omega(mode));
        EXPECT_NEAR(zeta / (0.5 * eta * share), 1.0, 0.01) << "zeta " << zeta;
        RecordProperty("loss_factor_mode3_zeta", std::to_string(zeta));
      }
      const std::string name =
          std::string(loss_factor ? "loss_factor" : "viscous") + "_mode" + std::to_string(mode);
      RecordProperty(name + "_zeta", std::to_string(zeta));
      RecordProperty(name + "_zeta_ratio", std::to_string(zeta / exact));
    }
  }
}

// A 100-tooth loop on a 22-tooth crank and a 48-tooth cam on a slide set to 300 N, at rest
// over 20 ms: the span tension stays at the preload (the adjuster's aim) within 1 %.
TEST_P(BeltModels, LoopAtRestHoldsItsPreload) {
  auto m = assemble(crank_cam(belt_for(GetParam()), 0.0));
  EXPECT_NEAR(m->static_tension_n, 300.0, 300.0 * kPreloadTolerance);
  const SimulationResult r = simulate_window(*m, 0.0, 2e-3, 11);
  const int N = r.teeth;
  double worst = 0.0;  // N, the largest departure of the spans' mean tension from 300 N
  for (long s = 0; s < static_cast<long>(r.time_s.size()); ++s) {
    double sum = 0.0;
    int joints = 0;
    for (int i = 0; i < N; ++i) {
      const double* q = &r.tooth_state[(s * N + i) * 6];
      const Eigen::Vector2d p(q[0], q[1]);
      bool free = true;
      for (int j = 0; j < m->pulleys; ++j) {
        if ((p - m->centers_m[j]).norm() <
            m->placement.circles[j].radius + 2.0 * belt_for(GetParam()).pitch_m) {
          free = false;
        }
      }
      if (!free) continue;
      sum += r.cord_force_n[s * N + i];
      ++joints;
    }
    ASSERT_GT(joints, 10);
    EXPECT_NEAR(sum / joints, 300.0, 3.0) << "at t = " << r.time_s[s] << " s";
    worst = std::max(worst, std::abs(sum / joints - 300.0));
  }
  RecordProperty("static_tension_n", std::to_string(m->static_tension_n));
  RecordProperty("largest_span_tension_change_n", std::to_string(worst));
}

// The first harmonic, at the tooth frequency, of the distance from the centre of a pulley
// of z grooves to the line a string (no bending stiffness) leaves it along: the support
// function h(phi) = max over the cord's points on the circle R of R cos(angle from the
// line's normal), phi the pulley's angle. A continuous cord lies on the circle except
// over each tooth, whose rigid chord b spans beta = 2 asin(b / 2R): h = R outside the
// chords, R max(cos phi, cos(beta - phi)) over one (phi from its start). Over a groove
// period Theta = 2 pi / z the harmonic is
//   H = (2 / Theta) | int_0^beta R (max(cos phi, cos(beta - phi)) - 1) exp(-2 pi i phi /
//   Theta) dphi |,
// 0.00675 mm on the 22-groove crank of a 9.525 mm belt with 3 mm teeth (the paper's chain,
// one chord per pitch: 0.138 mm, 26 dB more). By Simpson's rule, m.
double continuous_cord_harmonic_m(double R, int z, double b) {
  const double theta = 2.0 * M_PI / z, beta = 2.0 * std::asin(b / (2.0 * R));
  const int steps = 20000;
  std::complex<double> sum = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double phi = beta * k / steps;
    const double w = k == 0 || k == steps ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    const double h = R * (std::max(std::cos(phi), std::cos(beta - phi)) - 1.0);
    sum += w * h * std::polar(1.0, -2.0 * M_PI * phi / theta);
  }
  return 2.0 / theta * std::abs(sum * beta / (3.0 * steps));
}

// Quasi-static departure and arrival: a string belt (no bending stiffness, no bending
// damping) of 8 segments per land on the 22-tooth crank at 20 r/min and the 48-tooth cam
// (the meshing frequency, 7.3 Hz, a ninth of the spans' first mode). 5 mm from either end
// of either span the line should move at the tooth frequency as (1 - s/l) of the near
// pulley's departure (or arrival) line plus s/l of the far one's, the continuous cord's
// closed form (above) for each, a string's arrival being its departure run backwards: the
// bound is 10 % of the near part plus all of the far part. The closed form's pulley is
// rigid and its cord inextensible, so the lands are made 1000 times stiffer (the seat sinks
// 0.04 um at 300 N; the land's compliance length sqrt(T p / 2 k) is 0.04 mm) and the cord
// 100 times (0.07 um of stretch a pitch). The measured and closed-form amplitudes are
// recorded per span end (scripts/verification_table.py, docs/verification-measured.md).
// Two further sources, physical ones, that the closed form leaves out (the disabled
// StringDepartureSources below measure them):
// - the lands' compliance: with the paper's lands (1e6 N/m a point, a 0.04 mm seat) the
//   tension's kink at each groove's edge, T b / R, sinks the land over
//   sqrt(T p / 2 k) = 1.2 mm, converged once the segments are shorter than that (the belt's
//   bending stiffness spreads the kink over sqrt(EI / T) = 5.6 mm instead);
// - the stretched belt's pitch against the grooves' (with the paper's cord at 300 N): the
//   teeth arriving on the cam meet their grooves off centre, the flanks taking up the
//   mismatch.
struct StringDeparture {
  int land_segments = 8;
  bool paper_lands = false;    // the paper's land and back stiffness, not 1000 times it
  bool paper_cord = false;     // the paper's cord stiffness, not 100 times it
  bool paper_damping = false;  // the paper's bending damping, converted to the land
};

// One span end's first harmonic at the tooth frequency, 5 mm from the end, m: measured,
// and the closed form's near and far parts.
struct SpanEndHarmonic {
  std::string name;  // "leaving_crank", "arriving_on_cam", ...
  double measured_m;
  double near_m;
  double far_m;
};

std::vector<SpanEndHarmonic> departure_harmonics(const StringDeparture& c) {
  BeltSpec belt = belt_for({BeltModelKind::kLand, c.land_segments});
  belt.bending_stiffness_n_m_per_rad = 0.0;
  if (!c.paper_damping) belt.bending_damping_n_m_s_per_rad = 0.0;
  if (!c.paper_cord) belt.cord_stiffness_n *= 100.0;
  const double rpm = 20.0;
  ModelSpec spec = crank_cam(belt, rpm);
  if (!c.paper_lands) {
    spec.contact.radial_stiffness_n_per_m *= 1000.0;
    spec.contact.back_stiffness_n_per_m *= 1000.0;
    spec.contact.flank_stiffness_n_per_m *= 1000.0;
  }
  // The window below is simulate_window's own; the spec's record (2 + 2 revolutions at
  // 20 r/min) would be refused by the run's size estimate.
  spec.simulation.settle_revolutions = 0.0;
  spec.simulation.record_revolutions = 0.01;
  auto m = assemble(spec);
  const double period = 60.0 / (22.0 * rpm);  // s, one groove
  const long samples = 200;
  const SimulationResult r = simulate_window(*m, 0.4, period / samples, samples);
  const double b = spec.belt.tooth_width_m;
  const double closed_form[2] = {continuous_cord_harmonic_m(m->placement.circles[0].radius, 22, b),
                                 continuous_cord_harmonic_m(m->placement.circles[1].radius, 48, b)};
  std::vector<SpanProbes> lines = span_lines(*m);
  EXPECT_EQ(lines.size(), 2u);
  sample_lines(lines, m->link_geometry, m->teeth * m->links_per_pitch, r.time_s, r.link_state,
               {1.0 / period});
  std::vector<SpanEndHarmonic> ends;
  for (SpanProbes& line : lines) {
    const double s0 = 0.005, l = line.length_m;
    line.position_m = {s0, l - s0};
    std::vector<SpanProbes> one{line};
    sample_lines(one, m->link_geometry, m->teeth * m->links_per_pitch, r.time_s, r.link_state,
                 {1.0 / period});
    for (int end = 0; end < 2; ++end) {
      const int near = end == 0 ? line.from : line.to, far = end == 0 ? line.to : line.from;
      ends.push_back({(end == 0 ? "leaving_" : "arriving_on_") + spec.pulleys[near].name,
                      std::abs(one[0].displacement_amplitude_m[end]),
                      (1.0 - s0 / l) * closed_form[near], s0 / l * closed_form[far]});
    }
  }
  return ends;
}

// Records each span end's measured and closed-form amplitude, um.
void record_harmonics(const std::vector<SpanEndHarmonic>& ends) {
  for (const SpanEndHarmonic& e : ends) {
    ::testing::Test::RecordProperty(e.name + "_measured_um", std::to_string(e.measured_m * 1e6));
    ::testing::Test::RecordProperty(e.name + "_closed_form_um",
                                    std::to_string((e.near_m + e.far_m) * 1e6));
  }
}

TEST(LandModel, StringDepartsAndArrivesAsAContinuousCord) {
  const std::vector<SpanEndHarmonic> ends = departure_harmonics({});
  ASSERT_EQ(ends.size(), 4u);
  for (const SpanEndHarmonic& e : ends) {
    EXPECT_NEAR(e.measured_m, e.near_m + e.far_m, 0.1 * e.near_m + e.far_m) << e.name;
  }
  record_harmonics(ends);
}

// The sources the closed form leaves out, each moving its span end beyond the closed form's
// bound: the paper's lands (at 4, 8 and 16 segments: the compliance length's convergence),
// the paper's cord (the stretched pitch, on the line arriving on the cam) and the paper's
// bending damping. Disabled: run by scripts/verification_table.py, not by ctest (a minute).
struct DepartureSource {
  std::string name;
  StringDeparture departure;
  std::string end;  // the span end the source moves
};

class StringDepartureSources : public ::testing::TestWithParam<DepartureSource> {};

TEST_P(StringDepartureSources, MoveTheLineBeyondTheClosedForm) {
  const std::vector<SpanEndHarmonic> ends = departure_harmonics(GetParam().departure);
  ASSERT_EQ(ends.size(), 4u);
  bool found = false;
  for (const SpanEndHarmonic& e : ends) {
    if (e.name != GetParam().end) continue;
    found = true;
    EXPECT_GT(e.measured_m, 1.1 * e.near_m + 2.0 * e.far_m) << e.name;
  }
  EXPECT_TRUE(found) << GetParam().end;
  record_harmonics(ends);
}

INSTANTIATE_TEST_SUITE_P(
    DISABLED_LandModel, StringDepartureSources,
    ::testing::Values(DepartureSource{"PaperLands4", {4, true, false, false}, "leaving_crank"},
                      DepartureSource{"PaperLands8", {8, true, false, false}, "leaving_crank"},
                      DepartureSource{"PaperLands16", {16, true, false, false}, "leaving_crank"},
                      DepartureSource{"PaperCord", {8, false, true, false}, "arriving_on_cam"},
                      DepartureSource{"PaperDamping", {8, false, false, true}, "leaving_crank"}),
    [](const ::testing::TestParamInfo<DepartureSource>& info) { return info.param.name; });

// The closed form itself: 0.00675 mm on the 22-groove crank (a quadrature of 20,000 steps
// against one of 200,000, done once by hand: 0.0067500 mm).
TEST(LandModel, ContinuousCordHarmonicOnTheCrank) {
  const double R = 22 * 9.525e-3 / (2.0 * M_PI);
  EXPECT_NEAR(continuous_cord_harmonic_m(R, 22, 3e-3), 6.7500e-6, 1e-9);
}

// The wrapped land between two rigid teeth. Each tooth's chord b lies on the circle of the
// land segments' ends, so the land between two teeth leaves each clamped to its tooth's
// direction: p / (2R) off the land's own chord l = p - b (the tooth's and the land's
// half-angles). Lifted off the tip land between its ends, it is a beam under the tension
// alone, EI w'''' = T w'' (EI the land's, k_h (p - b)), whose middle stands
// theta_e lambda tanh(l / (4 lambda)) above its chord (lambda^2 = EI / T), so
//   lift = p / (2R) lambda tanh(l / (4 lambda)) - l^2 / (8 R)
// above the circle: in pure bending (lambda >> l) b l / (8 R), 73 um on the 22-groove crank
// with the paper's 3 mm tooth. The loop at rest on rigid seats (1e9 N/m), frictionless: on
// both pulleys every land whose ends and whose teeth's ends are seated follows it, the
// tension T its middle joint's. Measured at 300 N (lift against the closed form): 63.3
// against 64.3 um on the crank and 28.9 against 29.5 um on the cam with 8 segments (0.983,
// 0.982), 64.0 and 29.3 um with 16 (0.995, 0.994): the end joints' finite stiffness (EI over
// half a segment) converging as 1 / m. The tolerance: 3 % at 8 segments, 1.5 % at 16.
TEST(LandModel, WrappedLandArchesAsABeamBetweenItsTeeth) {
  for (const int segments : {8, 16}) {
    BeltSpec belt = testing::paper_belt(100);
    belt.model = BeltModelKind::kLand;
    belt.land_segments = segments;
    ModelSpec spec = crank_cam(belt, 0.0);
    spec.contact.radial_stiffness_n_per_m = 1e9;
    spec.contact.back_stiffness_n_per_m = 1e9;
    spec.contact.friction_coefficient = 0.0;
    auto m = assemble(spec);
    const MultibodySystem& sys = *m->system;
    const int L = m->links_per_pitch;
    auto end = [&](int body, double side) -> Eigen::Vector2d {
      double q[3];
      for (int k = 0; k < 3; ++k) q[k] = m->y0[sys.free_index(body, k)];
      const double length = m->link_geometry[body % L].pitch_m;
      const double offset = -m->links[body % L].centroid_offset_m;
      return Eigen::Vector2d(q[0], q[1]) +
             Eigen::Rotation2Dd(q[2]) * Eigen::Vector2d(0.5 * side * length, offset);
    };
    const double pitch = belt.pitch_m, land = pitch - belt.tooth_width_m;
    const double ei = belt.bending_stiffness_n_m_per_rad * land;
    const double k_joint = belt.cord_stiffness_n * L / pitch;
    const double tolerance = segments == 8 ? 0.03 : 0.015;
    for (int j = 0; j < m->pulleys; ++j) {
      const Eigen::Vector2d c = m->centers_m[j];
      const double circle = m->placement.circles[j].radius;
      int lands = 0;
      double lowest = 2.0, highest = 0.0, first_lift = 0.0, first_closed = 0.0, first_t = 0.0;
      for (int t = 0; t + 1 < m->teeth; ++t) {
        // Seated: this land's ends and its two teeth's far ends within 2 um of the circle.
        const int first = t * L + 1, last = t * L + segments;
        const double ends[] = {(end(first, -1.0) - c).norm(), (end(last, 1.0) - c).norm(),
                               (end(t * L, -1.0) - c).norm(), (end(last + 1, 1.0) - c).norm()};
        bool seated = true;
        for (const double r : ends) seated = seated && std::abs(r - circle) < 2e-6;
        if (!seated) continue;
        const int middle = t * L + segments / 2;  // its front end is the land's middle
        const double tension = k_joint * (end(middle + 1, -1.0) - end(middle, 1.0)).norm();
        const double R = 0.5 * (ends[0] + ends[1]);
        const double lambda = std::sqrt(ei / tension);
        const double closed =
            pitch / (2.0 * R) * lambda * std::tanh(land / (4.0 * lambda)) - land * land / (8.0 * R);
        const double lift = (end(middle, 1.0) - c).norm() - R;
        EXPECT_NEAR(lift / closed, 1.0, tolerance)
            << segments << " segments, pulley " << j << ", land " << t << ": " << lift * 1e6
            << " um against " << closed * 1e6 << " um at " << tension << " N";
        if (lands == 0) first_lift = lift, first_closed = closed, first_t = tension;
        lowest = std::min(lowest, lift / closed);
        highest = std::max(highest, lift / closed);
        ++lands;
      }
      EXPECT_GE(lands, j == 0 ? 6 : 18) << segments << " segments, pulley " << j;
      const std::string key = "land" + std::to_string(segments) + "_pulley" + std::to_string(j);
      RecordProperty(key + "_lands", std::to_string(lands));
      RecordProperty(key + "_tension_n", std::to_string(first_t));
      RecordProperty(key + "_lift_um", std::to_string(first_lift * 1e6));
      RecordProperty(key + "_closed_form_um", std::to_string(first_closed * 1e6));
      RecordProperty(key + "_ratio_min", std::to_string(lowest));
      RecordProperty(key + "_ratio_max", std::to_string(highest));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BeltModel, BeltModels,
                         ::testing::Values(BeltCase{BeltModelKind::kPaper, 1},
                                           BeltCase{BeltModelKind::kLand, 1},
                                           BeltCase{BeltModelKind::kLand, 2},
                                           BeltCase{BeltModelKind::kLand, 4}),
                         case_name);

}  // namespace
}  // namespace beltcore
