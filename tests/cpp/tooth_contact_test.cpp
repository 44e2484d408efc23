// Tooth-pulley contact: gap functions against their geometric definitions, and the
// element's derivatives against finite differences.
#include "beltcore/dynamics/tooth_contact.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace beltcore {
namespace {

struct Fixture {
  ElementGeometry element;
  PulleyContactGeometry pulley;
  ContactLaw law;
  double Rc = 0.0, psi = 0.0;

  Fixture() {
    element.pitch_m = 9.525e-3;
    element.centroid_offset_m = 0.339e-3;
    element.land_m = 0.686e-3;
    element.tooth_height_m = 3.5e-3;
    element.tooth_width_m = 3.0e-3;
    element.back_m = 1.3e-3;
    pulley.kind = ContactKind::kToothedTeeth;
    pulley.teeth = 22;
    psi = M_PI / 22;
    Rc = element.pitch_m / (2 * std::sin(psi));
    pulley.flank_radius_m = Rc * std::cos(psi) - element.land_m;
    pulley.land_radius_m = std::hypot(Rc * std::sin(psi), Rc * std::cos(psi) - element.land_m);
    pulley.root_radius_m = pulley.flank_radius_m - element.tooth_height_m - 0.2e-3;
    pulley.backlash_m = 0.2e-3;
    law.flank_stiffness_n_per_m = 5e5;
    law.flank_damping_n_s_per_m = 50;
    law.radial_stiffness_n_per_m = 1e6;
    law.radial_damping_n_s_per_m = 1000;
    law.back_stiffness_n_per_m = 1e6;
    law.back_damping_n_s_per_m = 490;
    law.friction_coefficient = 0.3;
    law.force_height_m = 1.44e-3;
    law.force_angle_rad = 0.175;
    law.flank_angle_rad = 0.35;
  }

  // Inputs z for the element seated on groove 0 (pulley at the origin, angle 0), then
  // turned by `delta` about the pulley centre and lifted radially by `lift`.
  void seated(double delta, double lift, double* z) const {
    // Chord middle on the +x axis at Rc cos(psi); the belt runs counter-clockwise (+y),
    // the teeth point at the centre (-x).
    const double r = Rc * std::cos(psi) + lift;
    const double theta = M_PI / 2 + delta;  // element x axis
    const double cx = r * std::cos(delta), cy = r * std::sin(delta);
    // Centre of mass: centroid_offset towards the teeth (towards the pulley centre).
    z[0] = cx - element.centroid_offset_m * std::cos(delta);
    z[1] = cy - element.centroid_offset_m * std::sin(delta);
    z[2] = theta;
    for (int k = 3; k < 12; ++k) z[k] = 0.0;
    fill_input_rotations(z);
  }

  // The same inputs lifted 1 mm off the pulley (every point open), in `out`.
  const double* clear(const double* z) {
    std::copy(z, z + kElementInputs, clear_);
    clear_[0] += 1e-3;
    fill_input_rotations(clear_);
    return clear_;
  }
  double clear_[kElementInputs] = {};

  // Seated 20 um deep (lifted by -20 um), the centre moving radially at `speed` (m/s,
  // positive out): the lands' damper pulls (F = 20 N - 1000 N s/m x speed) above 20 mm/s.
  void penetrating(double speed, double* z) const {
    seated(0.0, -20e-6, z);
    z[3] = speed;  // the element's centre moves along x, radially
  }
};

// A contact with friction (stick damping 100 N s/m) and its frictionless twin: the
// difference of their forces on the tooth is the friction force (x, y, N).
struct FrictionPair {
  explicit FrictionPair(Fixture& fx)
      : contact(0, 1, fx.element, fx.pulley, with_stick_damping(fx.law, 0.3)),
        normal_only(0, 1, fx.element, fx.pulley, with_stick_damping(fx.law, 0.0)) {}
  static ContactLaw with_stick_damping(ContactLaw law, double mu) {
    law.stick_damping_n_s_per_m = 100.0;
    law.friction_coefficient = mu;
    return law;
  }
  Eigen::Vector2d friction(const double* z) const {
    double f[6], fn[6];
    contact.forces(0.0, z, f);
    normal_only.forces(0.0, z, fn);
    return {f[0] - fn[0], f[1] - fn[1]};
  }
  ToothPulleyContact contact, normal_only;
};

// The flank gaps are backlash/2 -+ s cos(b) + u sin(b), s = r delta the circumferential
// offset of the tooth root and u its lift; onset roots report them (plus the onset depth,
// 1 pm) while open.
TEST(ToothContact, FlankGapsFollowTheirDefinition) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  double z[kElementInputs], g[10];
  const double ca = std::cos(0.35), sa = std::sin(0.35);  // the flank inclination
  for (double delta : {0.0, 0.5e-3, -1.0e-3}) {
    for (double lift : {0.0, 0.3e-3}) {
      fx.seated(delta, lift, z);
      contact.initialise_modes(0.0, z);
      contact.roots(0.0, z, g);
      const double r_root = fx.pulley.flank_radius_m + lift;
      const double s = r_root * delta, u = lift;
      const double depth = ToothPulleyContact::kOnsetDepth;
      EXPECT_NEAR(g[2 * 3], std::max(0.1e-3 - s * ca + u * sa, u - 3.5e-3) + depth, 1e-12);
      EXPECT_NEAR(g[2 * 4], std::max(0.1e-3 + s * ca + u * sa, u - 3.5e-3) + depth, 1e-12);
      // Lands of a seated element touch the land circle; lifted radially by u, each land
      // point (off the lift direction) opens to hypot(Rc sin psi, Rc cos psi - PLD + u).
      const double land =
          std::hypot(fx.Rc * std::sin(fx.psi), fx.Rc * std::cos(fx.psi) - fx.element.land_m + lift);
      EXPECT_NEAR(g[0], land - fx.pulley.land_radius_m + depth, 1e-10);
    }
  }
}

// A tooth pushed 0.2 mm ahead of its groove closes the front flank: it becomes active
// and pushes the tooth back (the force on the pulley is opposite, torque about its axis).
TEST(ToothContact, FlankForceOpposesTheOffset) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  double z[kElementInputs], f[6];
  const double delta = 0.2e-3 / fx.pulley.flank_radius_m;
  fx.seated(delta, 0.0, z);
  contact.initialise_modes(0.0, z);
  EXPECT_TRUE(contact.active(3));
  EXPECT_FALSE(contact.active(4));
  contact.forces(0.0, z, f);
  const double penetration = 0.2e-3 * std::cos(0.35) - 0.1e-3;
  // Circumferential component on the tooth: -F cos(a) along +y (the running direction).
  const double F = 5e5 * penetration;
  const double ct = -std::sin(delta) * f[0] + std::cos(delta) * f[1];
  EXPECT_NEAR(ct, -F * std::cos(0.175), 1e-6 * F);
  EXPECT_NEAR(f[3], -f[0], 1e-12);
  EXPECT_NEAR(f[4], -f[1], 1e-12);
  EXPECT_GT(f[5], 0.0);  // the tooth drives the pulley forward (counter-clockwise)
}

// The force never pulls, yet a contact stays until its gap opens. A land point 20 um deep
// moving out at 50 mm/s (the damper would pull: -k g - c g' = 20 N - 50 N) exerts no force
// but stays in contact, its separation root the gap (negated); turned back at the same
// depth, it pushes with -k g - c g' at once. (Released at F = 0 instead, it would have no
// force until its gap opened and closed again, however deep it went meanwhile.)
TEST(ToothContact, PenetratingPointPushesAgainWhenItTurnsBack) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  const double lift = -20e-6, speed = 0.05;  // as in Fixture::penetrating
  const double ry = fx.Rc * std::cos(fx.psi) - fx.element.land_m + lift;
  const double r_land = std::hypot(fx.Rc * std::sin(fx.psi), ry);
  const double gap = r_land - fx.pulley.land_radius_m;
  const double rate = ry / r_land * speed;  // land gap rate moving out at `speed`
  ASSERT_LT(gap, -19e-6);
  double out[kElementInputs], in[kElementInputs], g[10], f[6];
  fx.penetrating(speed, out);
  fx.penetrating(-speed, in);
  ASSERT_LT(-1e6 * gap - 1000.0 * rate, -25.0);
  contact.initialise_modes(0.0, out);
  EXPECT_TRUE(contact.active(0));
  EXPECT_TRUE(contact.active(1));
  EXPECT_FALSE(contact.active(2));  // the tip is clear of the groove bottom
  contact.forces(0.0, out, f);
  EXPECT_EQ(std::abs(f[0]) + std::abs(f[1]) + std::abs(f[2]), 0.0);
  contact.roots(0.0, out, g);
  EXPECT_NEAR(g[0], -gap, 1e-12);
  EXPECT_NEAR(g[2], -gap, 1e-12);
  // Both lands push along their normals, each -k g - c g' (the modes unchanged).
  const double push = -1e6 * gap + 1000.0 * rate;
  contact.forces(0.0, in, f);
  EXPECT_NEAR(f[0], 2.0 * push * ry / r_land, 1e-6 * push);
  double normal[5], elastic[5];
  contact.normal_forces(in, normal, elastic);
  EXPECT_NEAR(normal[0], push, 1e-9 * push);
  EXPECT_NEAR(normal[1], push, 1e-9 * push);
  // The springs' part alone, -k g, also moving out (where the damper cancels the force).
  EXPECT_NEAR(elastic[0], -1e6 * gap, 1e-9 * push);
  EXPECT_NEAR(elastic[1], -1e6 * gap, 1e-9 * push);
  contact.normal_forces(out, normal, elastic);
  EXPECT_EQ(normal[0], 0.0);
  EXPECT_NEAR(elastic[0], -1e6 * gap, 1e-9 * push);
}

// An onset reports the point and its closing speed -g', the land gap's rate for the
// centre moving radially in at v: (ry / r_land) v; it is a strike when no other point of
// the pair touched before, not when a second point comes into contact after the first.
TEST(ToothContact, OnsetsReportTheClosingSpeedAndWhetherTheyStrike) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  const double speed = 0.4;
  double clear[kElementInputs], z[kElementInputs];
  fx.seated(0.0, 10e-6, clear);
  contact.initialise_modes(0.0, clear);
  ASSERT_TRUE(contact.dormant());
  ContactOnset onsets[ToothPulleyContact::kMaxPoints];
  EXPECT_EQ(contact.last_onsets(onsets, ToothPulleyContact::kMaxPoints), 0);
  fx.seated(0.0, 0.0, z);
  z[3] = -speed;  // moving in, radially
  const double ry = fx.Rc * std::cos(fx.psi) - fx.element.land_m;
  const double closing = ry / std::hypot(fx.Rc * std::sin(fx.psi), ry) * speed;
  int found[10] = {0};
  found[0] = -1;                                     // the rear land's onset root falls
  EXPECT_TRUE(contact.update_modes(0.0, found, z));  // the damper's force jumps: restart
  ASSERT_EQ(contact.last_onsets(onsets, ToothPulleyContact::kMaxPoints), 1);
  EXPECT_EQ(onsets[0].point, 0);
  EXPECT_NEAR(onsets[0].speed_m_per_s, closing, 1e-12 * closing);
  EXPECT_TRUE(onsets[0].strike);
  found[0] = 0;
  found[2] = -1;  // then the front land's
  EXPECT_TRUE(contact.update_modes(0.0, found, z));
  ASSERT_EQ(contact.last_onsets(onsets, ToothPulleyContact::kMaxPoints), 1);
  EXPECT_EQ(onsets[0].point, 1);
  EXPECT_NEAR(onsets[0].speed_m_per_s, closing, 1e-12 * closing);
  EXPECT_FALSE(onsets[0].strike);
  // A separation is no onset; the last update's list is replaced, not kept.
  found[2] = 1;
  EXPECT_FALSE(contact.update_modes(0.0, found, z));
  EXPECT_EQ(contact.last_onsets(onsets, ToothPulleyContact::kMaxPoints), 0);
}

// Friction bears on the contact spring's load -k g, not on the damper's part: a point
// moving out, its normal force clamped at 0 by the damper, still sticks up to mu k |g|
// (its stick root). At the gap's opening (no load) it has no friction and no stop to
// watch (its friction root stays at 1), and a slip "stop" reported for it turns it the
// other way instead of sticking it (a stick spring would hold it with nothing to bound
// it).
TEST(ToothContact, FrictionBearsOnTheSpringsLoad) {
  Fixture fx;
  FrictionPair pair(fx);
  ToothPulleyContact& contact = pair.contact;
  double z[kElementInputs], g[10];
  fx.penetrating(0.05, z);  // moving out: the lands' force is clamped at 0
  contact.initialise_modes(0.0, z);
  ASSERT_TRUE(contact.active(0));
  ASSERT_TRUE(contact.active(1));
  double normal[5], elastic[5];
  contact.normal_forces(z, normal, elastic);
  EXPECT_EQ(normal[0] + normal[1], 0.0);
  contact.roots(0.0, z, g);
  EXPECT_NEAR(g[1], 0.3 * elastic[0], 1e-9);  // sticking, anchored here: mu k |g| - 0
  EXPECT_NEAR(g[3], 0.3 * elastic[1], 1e-9);
  // At the gap's opening there is no load to speak of (2 pm in: mu k |g| below
  // kFrictionFloor): no friction, no root; a reported stop flips it.
  double open[kElementInputs];
  fx.seated(0.0, -2e-12, open);
  open[3] = 0.05, open[4] = 0.01;  // moving out and sliding
  fill_input_rotations(open);
  contact.initialise_modes(0.0, open);
  pair.normal_only.initialise_modes(0.0, open);
  ASSERT_TRUE(contact.active(0));
  contact.roots(0.0, open, g);
  EXPECT_EQ(g[1], 1.0);
  EXPECT_EQ(g[3], 1.0);
  int found[10] = {0};
  found[1] = found[3] = -1;
  contact.update_modes(0.0, found, open);  // a slip "stop"
  contact.roots(0.0, open, g);
  EXPECT_EQ(g[1], 1.0);
  EXPECT_EQ(g[3], 1.0);
  EXPECT_LT(pair.friction(open).norm(), 2 * ToothPulleyContact::kFrictionFloor);
}

// A tooth landing while it slides along the pulley slips from its onset: friction bears
// on the contact spring's load (none yet at the onset's gap), so the stick damper alone
// would be past the limit. Sticking instead, its stick limit started below 0 and was
// never seen to cross: the point stuck on whatever its tangential force (five times mu F
// on a loaded driver's flanks). Pressed 10 um in, still
// sliding, it slips with mu (-k g) against the slip, its slip root positive.
TEST(ToothContact, ALandingWhileSlidingSlipsFromItsOnset) {
  Fixture fx;
  FrictionPair pair(fx);
  ToothPulleyContact& contact = pair.contact;
  double z[kElementInputs], g[10];
  fx.seated(0.0, 0.0, z);
  z[3] = -0.01;  // landing at 10 mm/s
  z[4] = 0.5;    // while sliding at 0.5 m/s
  int found[10] = {0};
  found[0] = found[2] = -1;  // both lands' onset roots fall
  for (ToothPulleyContact* c : {&pair.contact, &pair.normal_only}) {
    c->initialise_modes(0.0, fx.clear(z));
    c->update_modes(0.0, found, z);
    ASSERT_TRUE(c->active(0));
  }
  contact.roots(0.0, z, g);
  EXPECT_GT(g[1], 0.0);  // slipping (with no load yet, no stop to watch: 1)
  EXPECT_GT(g[3], 0.0);
  // 10 um in, still landing and sliding: the friction force, the contact's force less its
  // normal part, is mu (-k g) against the slip.
  double in[kElementInputs];
  fx.seated(0.0, -10e-6, in);
  in[3] = z[3], in[4] = z[4];
  fill_input_rotations(in);
  contact.roots(0.0, in, g);
  EXPECT_GT(g[1], 0.0);
  double normal[5], elastic[5];
  contact.normal_forces(in, normal, elastic);
  const Eigen::Vector2d friction = pair.friction(in);
  const double limit = 0.3 * (elastic[0] + elastic[1]);
  EXPECT_GT(limit, 1.0);
  // (each land's friction along the tangent at its point, (Rc cos psi - PLD, +-p/2) from
  // the pulley centre, 10 um in: their sum has the cosine of that point's angle)
  const double x = fx.Rc * std::cos(fx.psi) - 10e-6 - fx.element.land_m;
  const double along = x / std::hypot(x, 0.5 * fx.element.pitch_m);
  EXPECT_NEAR(friction.norm(), limit * along, 1e-9 * limit);
  EXPECT_LT(friction.y(), 0.0);
}

// A point that sticks again is anchored just inside the limit, its stick root starting
// at kStickMargin mu F > 0 (anchored at the limit itself it started at 0, and a limit
// reached right after was never seen). A slipping point whose load falls keeps slipping
// while it stands: its anchor, mu F / k behind it, moves at mu g' (the root was the slip
// alone, 0 here, and the stop it reported was never seen either).
TEST(ToothContact, RestickingStartsInsideTheLimitAndUnloadingSlipsOn) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  double z[kElementInputs], g[10];
  fx.seated(0.0, -20e-6, z);  // 20 um deep: 20 N on each land, at rest
  contact.initialise_modes(0.0, z);
  ASSERT_TRUE(contact.active(0));
  int found[10] = {0};
  // Slipping: from stick, push the rear land to its limit by a stretch (moved along +y).
  double moved[kElementInputs];
  std::copy(z, z + kElementInputs, moved);
  moved[1] += 10e-6;  // 10 N of stick spring against mu F = 6 N,
  moved[4] = 1e-3;    // still moving that way at 1 mm/s
  found[1] = -1;
  contact.update_modes(0.0, found, moved);
  contact.roots(0.0, moved, g);
  ASSERT_GT(g[1], 0.0);  // slipping (its root: the anchor moving, mode x slip + mu g')
  // Unloading while standing: moving out at 1 mm/s along the rear land point's radius
  // (at -p/2 along the belt, PLD inside the pitch line): g' = 1 mm/s, no slip.
  double out[kElementInputs];
  std::copy(moved, moved + kElementInputs, out);
  // (element x along global +y: the local (-p/2, PLD - centroid) lies at
  // (centroid - PLD, -p/2) from the centre of mass)
  const double a = std::atan2(moved[1] - 0.5 * fx.element.pitch_m,
                              moved[0] + fx.element.centroid_offset_m - fx.element.land_m);
  out[3] = 1e-3 * std::cos(a);
  out[4] = 1e-3 * std::sin(a);
  contact.roots(0.0, out, g);
  EXPECT_NEAR(g[1], 0.3 * 1e-3, 1e-9);
  // Sticking again at rest: the stick root starts at kStickMargin mu F.
  contact.update_modes(0.0, found, moved);
  contact.roots(0.0, moved, g);
  double normal[5], elastic[5];
  contact.normal_forces(moved, normal, elastic);
  EXPECT_NEAR(g[1], ToothPulleyContact::kStickMargin * 0.3 * elastic[0], 1e-9);
  EXPECT_GT(g[1], 0.0);
}

// With a damping ramp d the damper's coefficient rises as ADAMS' STEP(x, 0, 0, d, c) =
// c u^2 (3 - 2 u), u = x / d, over the first d of penetration x: continuous at onset
// (no damper force at x = 0), half of it at u = 1/2, all of it from x = d on.
TEST(ToothContact, DampingRampsInAsAdamsStep) {
  Fixture fx;
  fx.law.friction_coefficient = 0.0;
  ContactLaw ramped = fx.law;
  ramped.damping_ramp_m = 1e-5;
  ToothPulleyContact full(0, 1, fx.element, fx.pulley, fx.law);
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, ramped);
  for (const double lift : {-2.5e-6, -5e-6, -10e-6, -20e-6}) {
    double z[kElementInputs], normal[5], elastic[5], paper[5];
    fx.seated(0.0, lift, z);
    z[3] = -0.01;  // moving in at 10 mm/s
    contact.initialise_modes(0.0, z);
    full.initialise_modes(0.0, z);
    contact.normal_forces(z, normal, elastic);
    full.normal_forces(z, paper);  // the paper's law: spring plus the whole damper
    const double x = elastic[0] / 1e6, u = std::min(1.0, x / 1e-5);
    EXPECT_NEAR(normal[0] - elastic[0], u * u * (3.0 - 2.0 * u) * (paper[0] - elastic[0]), 1e-12)
        << lift;
  }
}

// Value and automatic derivatives agree with central finite differences.
TEST(ToothContact, DerivativesMatchFiniteDifferences) {
  Fixture fx;
  ToothPulleyContact contact(0, 1, fx.element, fx.pulley, fx.law);
  double z[kElementInputs];
  fx.seated(0.25e-3 / fx.pulley.flank_radius_m, -0.02e-3, z);
  z[3] = 0.01, z[4] = 0.7, z[5] = 60.0, z[11] = 20.0;  // moving: friction in its linear range
  contact.initialise_modes(0.0, z);
  ElementAd zad[12], fad[6];
  for (int j = 0; j < 12; ++j) {
    zad[j].value() = z[j];
    zad[j].derivatives() = Eigen::Matrix<double, 12, 1>::Unit(j);
  }
  contact.forces(0.0, zad, fad);
  double f[6];
  contact.forces(0.0, z, f);
  for (int o = 0; o < 6; ++o) EXPECT_DOUBLE_EQ(fad[o].value(), f[o]);
  for (int j = 0; j < 12; ++j) {
    const double h = j == 2 || j == 8 ? 1e-7 : (j < 6 || (j >= 6 && j < 9) ? 1e-9 : 1e-6);
    double zp[kElementInputs], zm[kElementInputs], fp[6], fm[6];
    std::copy(z, z + 12, zp);
    std::copy(z, z + 12, zm);
    zp[j] += h;
    zm[j] -= h;
    fill_input_rotations(zp);
    fill_input_rotations(zm);
    contact.forces(0.0, zp, fp);
    contact.forces(0.0, zm, fm);
    for (int o = 0; o < 6; ++o) {
      const double fd = (fp[o] - fm[o]) / (2 * h);
      EXPECT_NEAR(fad[o].derivatives()[j], fd, 1e-4 * (std::abs(fd) + 1.0)) << o << "," << j;
    }
  }
}

}  // namespace
}  // namespace beltcore
