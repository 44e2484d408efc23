#include "beltcore/dynamics/tooth_contact.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "beltcore/common/error.hpp"
#include "beltcore/dynamics/planar.hpp"

namespace beltcore {

namespace {

template <typename S>
double value_of(const S& x) {
  if constexpr (std::is_same_v<S, double>) {
    return x;
  } else {
    return x.value();
  }
}

}  // namespace

template <typename S>
struct ToothPulleyContact::PointState {
  S gap;                          // m, positive open
  S gap_rate;                     // m/s
  double gate = 0.0;              // onset root value (m): the gap, or for a flank max(gap, u - h)
  double stiffness = 0.0;         // N/m
  double damping = 0.0;           // N s/m
  planar::Vec<S> normal;          // unit, on the tooth, along the gap's gradient
  planar::Vec<S> position;        // application point, global, m
  planar::Vec<S> arm;             // from the tooth's centre of mass to the point, m
  planar::Vec<S> slip_direction;  // unit, perpendicular to the normal
  S slip;                         // tooth point velocity relative to the pulley surface, m/s
};

template <typename S>
struct ToothPulleyContact::Frames {
  planar::Rotation<S> tooth;   // the element's rotation
  planar::Rotation<S> pulley;  // the pulley's rotation
  // Groove frame at the tooth root, shared by both flanks (filled at the first flank).
  bool groove = false;
  planar::Vec<S> er, et;  // radial and circumferential unit vectors at the root
  S s, u;                 // circumferential offset from the groove centre, lift (m)
  S s_rate, r_rate;       // their rates (m/s): of s, and of the root's radius
};

template <typename S>
ToothPulleyContact::Frames<S> ToothPulleyContact::frames(const S* z) const {
  Frames<S> f;
  f.tooth = input_rotation(z, 0);
  f.pulley = input_rotation(z, 1);
  return f;
}

ToothPulleyContact::ToothPulleyContact(int tooth_body, int pulley_body,
                                       const ElementGeometry& element,
                                       const PulleyContactGeometry& pulley, const ContactLaw& law)
    : ForceElementT(tooth_body, pulley_body), element_(element), pulley_(pulley), law_(law) {
  BELTCORE_DEMAND(pulley_body >= 0, "a tooth contact needs a pulley body");
  force_cos_ = std::cos(law_.force_angle_rad), force_sin_ = std::sin(law_.force_angle_rad);
  flank_cos_ = std::cos(law_.flank_angle_rad), flank_sin_ = std::sin(law_.flank_angle_rad);
  if (element_.tooth_height_m > 0.0) {
    flank_height_m_ = std::clamp(law_.force_height_m, 0.0, element_.tooth_height_m);
    flank_half_width_m_ =
        0.5 * element_.tooth_width_m * std::sqrt(1.0 - flank_height_m_ / element_.tooth_height_m);
  }
  switch (pulley_.kind) {
    case ContactKind::kToothedTeeth:
      if (pulley_.tooth_lands) {
        kinds_ = {ContactPoint::kLandRear, ContactPoint::kLandFront, ContactPoint::kTip,
                  ContactPoint::kFlankFront, ContactPoint::kFlankRear};
        point_count_ = 5;
      } else {
        kinds_ = {ContactPoint::kTip, ContactPoint::kFlankFront, ContactPoint::kFlankRear};
        point_count_ = 3;
      }
      BELTCORE_DEMAND(pulley_.teeth > 0 && pulley_.land_radius_m > 0.0 &&
                          pulley_.flank_radius_m > 0.0 && pulley_.root_radius_m > 0.0,
                      "toothed pulley geometry");
      break;
    case ContactKind::kPlainTeeth:
      kinds_[0] = ContactPoint::kPlainTip;
      point_count_ = 1;
      break;
    case ContactKind::kBack:
      kinds_[0] = kinds_[1] = ContactPoint::kBack;
      point_count_ = 2;
      break;
    case ContactKind::kLand:
      kinds_[0] = ContactPoint::kLandRear;
      kinds_[1] = ContactPoint::kLandFront;
      point_count_ = 2;
      BELTCORE_DEMAND(pulley_.land_radius_m > 0.0, "land segment geometry");
      break;
  }
}

template <typename S>
bool ToothPulleyContact::near(const S* z) const {
  const double dx = value_of(z[0]) - value_of(z[6]);
  const double dy = value_of(z[1]) - value_of(z[7]);
  const double reach = reach_m();
  return dx * dx + dy * dy < reach * reach;
}

void ToothPulleyContact::radial_point(int i, double* ex, double* ey, double* radius) const {
  const ElementGeometry& e = element_;
  const double rear = -0.5 * e.pitch_m + e.fulcrum_offset_m;
  const double front = 0.5 * e.pitch_m + e.fulcrum_offset_m;
  switch (kinds_[i]) {
    case ContactPoint::kLandRear:
      *ex = rear, *ey = e.land_m, *radius = pulley_.land_radius_m;
      break;
    case ContactPoint::kLandFront:
      *ex = front, *ey = e.land_m, *radius = pulley_.land_radius_m;
      break;
    case ContactPoint::kTip:
      *ex = 0.0, *ey = e.land_m + e.tooth_height_m, *radius = pulley_.root_radius_m;
      break;
    case ContactPoint::kPlainTip:
      *ex = 0.0, *ey = e.land_m + e.tooth_height_m, *radius = pulley_.surface_radius_m;
      break;
    default:  // back points: rear and front fulcrum
      *ex = i == 0 ? rear : front;
      *ey = -e.back_m, *radius = pulley_.surface_radius_m;
      break;
  }
}

template <typename S>
void ToothPulleyContact::groove_frame(const S* z, Frames<S>& frames) const {
  if (frames.groove) return;
  using planar::Vec;
  const Vec<S> center{z[6], z[7]};
  const Vec<S> center_velocity{z[9], z[10]};
  const auto root = planar::point_motion(z, z + 3, frames.tooth, 0.0,
                                         element_.land_m - element_.centroid_offset_m);
  const Vec<S> rel = root.position - center;
  const S r = sqrt(planar::dot(rel, rel));
  frames.er = {rel.x / r, rel.y / r};
  frames.et = planar::perp(frames.er);
  const S bearing = atan2(rel.y, rel.x);
  const double groove_angle = 2.0 * M_PI / pulley_.teeth;
  const double k = std::round((value_of(bearing) - value_of(z[8])) / groove_angle);
  const S delta = bearing - z[8] - k * groove_angle;  // rad, offset from the groove centre
  frames.s = r * delta;                               // m, along the circumference
  frames.u = r - pulley_.flank_radius_m;              // m, lift above the seated position
  const Vec<S> vrel = root.velocity - center_velocity;
  frames.r_rate = planar::dot(frames.er, vrel);
  const S delta_rate = planar::dot(frames.et, vrel) / r - z[11];
  frames.s_rate = frames.r_rate * delta + r * delta_rate;
  frames.groove = true;
}

template <typename S>
S ToothPulleyContact::flank_gap(double side, const Frames<S>& frames) const {
  return 0.5 * pulley_.backlash_m - side * flank_cos_ * frames.s + flank_sin_ * frames.u;
}

double ToothPulleyContact::gate(int i, const double* z, Frames<double>& frames) const {
  // The same arithmetic as point_state's gap and gate, without the rates and directions.
  const ContactPoint kind = kinds_[i];
  if (kind != ContactPoint::kFlankFront && kind != ContactPoint::kFlankRear) {
    double ex = 0.0, ey = 0.0, radius = 0.0;
    radial_point(i, &ex, &ey, &radius);
    const planar::Vec<double> arm =
        planar::rotate(frames.tooth, ex, ey - element_.centroid_offset_m);
    const planar::Vec<double> rel{z[0] + arm.x - z[6], z[1] + arm.y - z[7]};
    return std::sqrt(planar::dot(rel, rel)) - radius;
  }
  groove_frame(z, frames);
  const double gap = flank_gap(kind == ContactPoint::kFlankFront ? 1.0 : -1.0, frames);
  return std::max(gap, frames.u - element_.tooth_height_m);
}

template <typename S>
ToothPulleyContact::PointState<S> ToothPulleyContact::point_state(int i, const S* z,
                                                                  Frames<S>& frames) const {
  using planar::Vec;
  const ElementGeometry& e = element_;
  const double cy = e.centroid_offset_m;
  const Vec<S> center{z[6], z[7]};
  const Vec<S> center_velocity{z[9], z[10]};
  const S omega = z[11];
  PointState<S> st;
  const ContactPoint kind = kinds_[i];

  // Radial contacts: a point of the element against a circle of the pulley.
  if (kind != ContactPoint::kFlankFront && kind != ContactPoint::kFlankRear) {
    double ex = 0.0, ey = 0.0, radius = 0.0;
    radial_point(i, &ex, &ey, &radius);
    const auto m = planar::point_motion(z, z + 3, frames.tooth, ex, ey - cy);
    const Vec<S> rel = m.position - center;
    const S r = sqrt(planar::dot(rel, rel));
    st.normal = {rel.x / r, rel.y / r};
    st.gap = r - radius;
    st.gap_rate = planar::dot(st.normal, m.velocity - center_velocity);
    st.gate = value_of(st.gap);
    st.position = m.position;
    st.arm = m.arm;
    st.slip_direction = planar::perp(st.normal);
    const Vec<S> surface = center_velocity + omega * planar::perp(rel);
    st.slip = planar::dot(st.slip_direction, m.velocity - surface);
    const bool back = kind == ContactPoint::kBack || kind == ContactPoint::kPlainTip;
    st.stiffness = back ? law_.back_stiffness_n_per_m : law_.radial_stiffness_n_per_m;
    st.damping = back ? law_.back_damping_n_s_per_m : law_.radial_damping_n_s_per_m;
    return st;
  }

  // Flanks, in the frame of the groove nearest to the tooth root.
  groove_frame(z, frames);
  const Vec<S>& er = frames.er;
  const Vec<S>& et = frames.et;
  const S& u = frames.u;
  const S& s_rate = frames.s_rate;
  const S& r_rate = frames.r_rate;
  const double ca = force_cos_, sa = force_sin_, cb = flank_cos_, sb = flank_sin_;
  const double side = kind == ContactPoint::kFlankFront ? 1.0 : -1.0;
  st.gap = flank_gap(side, frames);
  st.gap_rate = -side * cb * s_rate + sb * r_rate;
  st.normal = {-side * ca * et.x + sa * er.x, -side * ca * et.y + sa * er.y};
  st.gate = std::max(value_of(st.gap), value_of(u) - e.tooth_height_m);
  const auto m = planar::point_motion(z, z + 3, frames.tooth, side * flank_half_width_m_,
                                      e.land_m + flank_height_m_ - cy);
  st.position = m.position;
  st.arm = m.arm;
  st.slip_direction = planar::perp(st.normal);
  const Vec<S> surface = center_velocity + omega * planar::perp(m.position - center);
  st.slip = planar::dot(st.slip_direction, m.velocity - surface);
  st.stiffness = law_.flank_stiffness_n_per_m;
  st.damping = law_.flank_damping_n_s_per_m;
  return st;
}

template <typename S>
S ToothPulleyContact::normal_force(const PointState<S>& st) const {
  // Linear spring-damper on the penetration -gap. With a ramp d, the damper comes in
  // over the first d of penetration as in ADAMS' IMPACT function, its coefficient
  // STEP(x, 0, 0, d, c) = c u^2 (3 - 2 u), u = x / d (a cubic, flat at both ends), so the
  // force is continuous at onset and needs no integrator restart.
  const double ramp = law_.damping_ramp_m;
  const double depth = -value_of(st.gap);
  if (ramp > 0.0 && depth < ramp) {
    if (depth <= 0.0) return -st.stiffness * st.gap;
    const S x = -st.gap / ramp;
    return -st.stiffness * st.gap - x * x * (3.0 - 2.0 * x) * st.damping * st.gap_rate;
  }
  return -st.stiffness * st.gap - st.damping * st.gap_rate;
}

template <typename S>
S ToothPulleyContact::contact_force(const PointState<S>& st) const {
  // The force never pulls: where the damper would (a point moving out faster than the
  // spring relaxes, g' > -k g / c) the point stays in contact with no force.
  const S normal = normal_force(st);
  return value_of(normal) > 0.0 ? normal : S(0.0);
}

template <typename S>
S ToothPulleyContact::friction_load(const PointState<S>& st) const {
  // The contact spring's force -k g: friction bears on the load the deformation carries,
  // not on the damper's part, whether it pushes (the onset's spike c v) or pulls the
  // force down (a point moving out), nor on the teeth's 60-75 kHz cord vibrations, which
  // the damper follows: they carry the limit past the stick spring's force and back
  // within microseconds, a stick-slip switch at every swing.
  const S elastic = -st.stiffness * st.gap;
  return value_of(elastic) > 0.0 ? elastic : S(0.0);
}

template <typename S>
S ToothPulleyContact::stick_stretch(int i, const PointState<S>& st, const S* z,
                                    const Frames<S>& frames) const {
  // From the anchor, a material point of the pulley fixed at the last stick onset, to
  // the tooth point, along the slip direction.
  const planar::Vec<S> r = planar::rotate(frames.pulley, anchor_[i].x(), anchor_[i].y());
  const planar::Vec<S> anchor{z[6] + r.x, z[7] + r.y};
  return planar::dot(st.slip_direction, st.position - anchor);
}

template <typename S>
S ToothPulleyContact::stick_force(int i, const PointState<S>& st, const S* z,
                                  const Frames<S>& frames) const {
  // Tangential spring-damper between the tooth point and its anchor.
  return -st.stiffness * stick_stretch(i, st, z, frames) - law_.stick_damping_n_s_per_m * st.slip;
}

template <typename S>
void ToothPulleyContact::compute(double /*t*/, const S* z, S* f) const {
  for (int j = 0; j < 6; ++j) f[j] = S(0.0);
  if (!near(z)) return;
  const bool friction = law_.friction_coefficient > 0.0;
  Frames<S> fr = frames(z);
  for (int i = 0; i < point_count_; ++i) {
    if (!active_[i]) continue;
    const PointState<S> st = point_state(i, z, fr);
    const S normal = contact_force(st);
    S tangential = S(0.0);
    if (friction) {
      tangential = friction_mode_[i] == 0
                       ? stick_force(i, st, z, fr)
                       : S(-law_.friction_coefficient * friction_mode_[i] * friction_load(st));
    }
    const planar::Vec<S> force{normal * st.normal.x + tangential * st.slip_direction.x,
                               normal * st.normal.y + tangential * st.slip_direction.y};
    const planar::Vec<S> center{z[6], z[7]};
    f[0] += force.x;
    f[1] += force.y;
    f[2] += planar::cross(st.arm, force);
    f[3] -= force.x;
    f[4] -= force.y;
    f[5] -= planar::cross(st.position - center, force);
  }
}

double ToothPulleyContact::slip_root(int i, const PointState<double>& st, double load) const {
  // While slipping, the stick anchor follows the point at the Coulomb limit: it sits
  // mu N / k behind it (N the load, friction_load), so it moves at slip - mode mu N' / k
  // along the slip, with N' = -k g' exactly (the stick spring has the contact's own
  // stiffness). The point sticks again when the anchor stops. A point whose load falls
  // while it stands (a loaded tooth unloading) thus slips on; and the stick root's rate
  // is -k times this root, so a crossing of the limit starts a slip whose root is
  // positive. Without a load to speak of (below kFrictionFloor) there is no friction to
  // stop: no root.
  if (!holds(load)) return 1.0;
  return friction_mode_[i] * st.slip + law_.friction_coefficient * st.gap_rate;
}

void ToothPulleyContact::roots(double /*t*/, const double* z, double* g) const {
  for (int j = 0; j < root_count(); ++j) g[j] = 1.0;
  if (!near(z)) {
    // Out of reach: an active point (left without a separation) reports a crossing.
    for (int i = 0; i < point_count_; ++i) g[kRootsPerPoint * i] = active_[i] ? -1.0 : 1.0;
    return;
  }
  const bool friction = law_.friction_coefficient > 0.0;
  Frames<double> fr = frames(z);
  for (int i = 0; i < point_count_; ++i) {
    double* gi = g + kRootsPerPoint * i;
    if (!active_[i]) {
      gi[0] = gate(i, z, fr) + kOnsetDepth;  // onset: the gap falls through -kOnsetDepth
      continue;
    }
    const PointState<double> st = point_state(i, z, fr);
    // Separation: the gap opens (a flank's own gap: leaving the groove does not release
    // a loaded flank).
    gi[0] = -st.gap;
    if (!friction) continue;
    gi[1] = friction_root(i, st, z, fr);
  }
}

void ToothPulleyContact::root_directions(int* direction) const {
  for (int i = 0; i < point_count_; ++i) {
    direction[kRootsPerPoint * i] = -1;      // onset and separation are both falling crossings
    direction[kRootsPerPoint * i + 1] = -1;  // stick limit reached, slip stopped
  }
}

void ToothPulleyContact::anchor_at(int i, const double* z, double stretch,
                                   const PointState<double>& st, const Frames<double>& frames) {
  // Anchor on the pulley `stretch` behind the tooth point along the slip direction.
  const double ax = st.position.x - stretch * st.slip_direction.x - z[6];
  const double ay = st.position.y - stretch * st.slip_direction.y - z[7];
  const double c = frames.pulley.c, s = frames.pulley.s;
  anchor_[i] = Eigen::Vector2d(c * ax + s * ay, -s * ax + c * ay);
}

void ToothPulleyContact::initialise_modes(double /*t*/, const double* z) {
  const bool reach = near(z);
  Frames<double> fr = frames(z);
  for (int i = 0; i < kMaxPoints; ++i) {
    active_[i] = false;
    friction_mode_[i] = 0;
    if (i >= point_count_ || !reach) continue;
    const PointState<double> st = point_state(i, z, fr);
    active_[i] = st.gate + kOnsetDepth < 0.0;
    anchor_at(i, z, 0.0, st, fr);  // stick with no tangential force
  }
  if (reach) settle_friction(z, fr);
}

double ToothPulleyContact::friction_root(int i, const PointState<double>& st, const double* z,
                                         const Frames<double>& frames) const {
  const double load = friction_load(st);
  // Stick until the stick spring's force reaches the Coulomb limit; slip until the anchor
  // stops.
  if (friction_mode_[i] == 0) {
    if (!holds(load)) return -1.0;  // nothing to stick with: slip (a root past 0)
    return law_.friction_coefficient * load -
           std::abs(st.stiffness * stick_stretch(i, st, z, frames));
  }
  return slip_root(i, st, load);
}

void ToothPulleyContact::switch_friction(int i, const double* z, Frames<double>& frames) {
  const PointState<double> st = point_state(i, z, frames);
  const double load = friction_load(st);
  const double limit = (1.0 - kStickMargin) * law_.friction_coefficient * load;
  if (friction_mode_[i] == 0) {
    // Stick to slip: the slip opposes the stick spring's force. At a true crossing of the
    // limit the slip root starts positive (slip_root). Where it does not, the crossing is
    // the step interpolant's and the velocities deny it (kStickMargin), or the point was
    // switched at the limit's edge: it sticks on, re-anchored just inside the limit.
    const double spring = -st.stiffness * stick_stretch(i, st, z, frames);
    friction_mode_[i] = spring > 0.0 ? -1 : 1;
    if (!(slip_root(i, st, load) > 0.0)) {
      friction_mode_[i] = 0;
      anchor_at(i, z, -(spring > 0.0 ? limit : -limit) / st.stiffness, st, frames);
    }
    return;
  }
  // Slip to stick, the stick spring's force carrying on from the slip's (to kStickMargin;
  // the stick damper's part -c slip starts there). With no load to speak of there is
  // nothing to stick with: the point slips on the other way, still with no friction.
  const int direction = friction_mode_[i];
  if (!holds(load)) {
    friction_mode_[i] = -direction;
    return;
  }
  friction_mode_[i] = 0;
  anchor_at(i, z, limit * direction / st.stiffness, st, frames);
}

void ToothPulleyContact::settle_friction(const double* z, Frames<double>& frames) {
  // A new mode whose friction root starts at or past 0 is never seen to cross it: a
  // point that came into contact sliding (its stick damper alone past the limit), or
  // one re-anchored exactly at the limit, would stick on whatever its tangential force.
  // Such points switch at once, until every friction root starts positive.
  if (!(law_.friction_coefficient > 0.0)) return;
  for (int pass = 0; pass < kFrictionPasses; ++pass) {
    bool switched = false;
    for (int i = 0; i < point_count_; ++i) {
      if (!active_[i]) continue;
      const PointState<double> st = point_state(i, z, frames);
      if (friction_root(i, st, z, frames) > 0.0) continue;
      switch_friction(i, z, frames);
      switched = true;
    }
    if (!switched) break;
  }
}

bool ToothPulleyContact::update_modes(double /*t*/, const int* found, const double* z) {
  // Only an onset makes the force jump (the damper's -c g' appears at g = 0, unless it
  // ramps in): it needs a re-initialisation. Separation (g = 0, where the force is
  // max(0, -c g') = 0) and the stick-slip changes keep the force continuous, so the new
  // mode takes over without restarting the integrator.
  bool discontinuous = false;
  const bool reach = near(z);
  Frames<double> fr = frames(z);
  onset_count_ = 0;
  const bool clear = dormant();  // before this event
  for (int i = 0; i < point_count_; ++i) {
    const int* fi = found + kRootsPerPoint * i;
    if (fi[0] != 0) {
      active_[i] = !active_[i];
      if (active_[i] && reach) {
        friction_mode_[i] = 0;
        const PointState<double> st = point_state(i, z, fr);
        anchor_at(i, z, 0.0, st, fr);
        onsets_[onset_count_++] = {i, std::max(0.0, -st.gap_rate), clear};
        // Even undamped (force continuous, its slope not) a restart keeps the step
        // across the kink accurate: without it the energy test drifts 2.5x more.
        discontinuous |= !(law_.damping_ramp_m > 0.0);
      }
      continue;
    }
    if (!active_[i] || fi[1] == 0 || !reach) continue;
    switch_friction(i, z, fr);
  }
  if (reach) settle_friction(z, fr);
  return discontinuous;
}

int ToothPulleyContact::last_onsets(ContactOnset* out, int capacity) const {
  const int count = std::min(onset_count_, capacity);
  std::copy(onsets_.begin(), onsets_.begin() + count, out);
  return count;
}

bool ToothPulleyContact::watch_roots(const double* z, double horizon_s) const {
  if (std::any_of(active_.begin(), active_.begin() + point_count_, [](bool a) { return a; })) {
    return true;
  }
  const double dx = z[0] - z[6], dy = z[1] - z[7];
  const double speed = std::hypot(z[3] - z[9], z[4] - z[10]);
  const double margin = 2.0 * speed * horizon_s + 1e-3;
  const double reach = reach_m() + margin;
  return dx * dx + dy * dy < reach * reach;
}

bool ToothPulleyContact::dormant() const {
  return std::none_of(active_.begin(), active_.begin() + point_count_, [](bool a) { return a; });
}

bool ToothPulleyContact::inert(const double* z) const { return dormant() || !near(z); }

void ToothPulleyContact::normal_forces(const double* z, double* out, double* elastic) const {
  const bool reach = near(z);
  Frames<double> fr = frames(z);
  for (int i = 0; i < point_count_; ++i) {
    out[i] = 0.0;
    if (elastic != nullptr) elastic[i] = 0.0;
    if (!active_[i] || !reach) continue;
    const PointState<double> st = point_state(i, z, fr);
    out[i] = contact_force(st);
    if (elastic != nullptr) elastic[i] = std::max(0.0, -st.stiffness * st.gap);
  }
}

double ToothPulleyContact::potential_energy(const double* z) const {
  if (!near(z)) return 0.0;
  double energy = 0.0;
  Frames<double> fr = frames(z);
  for (int i = 0; i < point_count_; ++i) {
    if (!active_[i]) continue;
    const PointState<double> st = point_state(i, z, fr);
    energy += 0.5 * st.stiffness * st.gap * st.gap;
    if (law_.friction_coefficient > 0.0 && friction_mode_[i] == 0) {
      const double stretch = stick_stretch(i, st, z, fr);
      energy += 0.5 * st.stiffness * stretch * stretch;
    }
  }
  return energy;
}

double ToothPulleyContact::dissipated_power(double /*t*/, const double* z) const {
  if (!near(z)) return 0.0;
  double power = 0.0;
  Frames<double> fr = frames(z);
  for (int i = 0; i < point_count_; ++i) {
    if (!active_[i]) continue;
    const PointState<double> st = point_state(i, z, fr);
    const double normal = contact_force(st);
    // What the spring loses and the bodies do not gain: c g'^2 (times the ramp's share),
    // or, while the damper would pull and the force is 0, the spring's whole -k g g'.
    power += -(st.stiffness * st.gap + normal) * st.gap_rate;
    if (law_.friction_coefficient > 0.0 && friction_mode_[i] != 0) {
      power += law_.friction_coefficient * friction_load(st) * std::abs(st.slip);
    } else if (law_.friction_coefficient > 0.0) {
      power += law_.stick_damping_n_s_per_m * st.slip * st.slip;
    }
  }
  return power;
}

template void ToothPulleyContact::compute<double>(double, const double*, double*) const;
template void ToothPulleyContact::compute<ElementAd>(double, const ElementAd*, ElementAd*) const;
template double ToothPulleyContact::stick_force<double>(int, const PointState<double>&,
                                                        const double*, const Frames<double>&) const;

}  // namespace beltcore
