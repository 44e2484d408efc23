#pragma once
/// Contact between one belt element (tooth + its pitch of belt) and one pulley, with the
/// force laws switched by gap functions computed from the geometry of the moving bodies.
///
/// Element frame (as in geometry/tooth_section.hpp): origin on the pitch (cord) line at
/// the tooth centre, x along the belt's running direction, y towards the teeth. The body
/// reference point is the element's centre of mass, at (0, centroid_offset).
///
/// Contact points and their gaps (positive open):
/// - toothed pulley wrapped by the teeth:
///   * land (rear and front): the belt land at each fulcrum, (x_fulcrum, PLD), on the
///     pulley's tip circle (paper: belt bottom land vs pulley tooth tip);
///   * tip: the tooth tip (0, PLD + h) on the groove bottom;
///   * flanks (front and rear): in the frame of the nearest groove, with s the tooth
///     root's circumferential offset from the groove centre and u its lift above its
///     seated position, g = backlash/2 -+ s cos(b) + u sin(b) for the groove's flank
///     inclination b; the force acts at the paper's "point of applied force" (height above
///     the land) along its "angle of applied force" a, (-+cos a e_t + sin a e_r). A flank
///     exists only while the tooth is in the groove (u < tooth height). (The flank
///     inclination must clear a tooth leaving along the tangent, whose root lags the groove
///     by about d^3 / (3 R^2) while rising d^2 / (2 R): a flank steeper than
///     atan(2 d / 3 R) over the engaged depth jams it.)
/// - plain pulley wrapped by the teeth: the tooth tip on the pulley surface;
/// - any pulley wrapped by the back: the back at the two fulcrums (y = -back);
/// - a land segment on a toothed pulley (kLand): the land at its two ends on the tip circle.
/// Normal law: linear spring-damper on the penetration, F = max(0, -k g - c g'), active
/// between onset (g falls through 0) and separation (g rises through 0 again). The force
/// never pulls: a point moving out faster than the damped spring relaxes (g' > -k g / c)
/// stays in contact with no force, and pushes again as soon as it turns back. (Separating
/// at F = 0 instead would leave such a point penetrating with no force until its gap
/// opened, however deep it was pushed back in meanwhile.) Friction:
/// Coulomb with an elastic stick phase, bearing on the contact spring's load F = -k g (not
/// on the damper's part): while sticking, a tangential spring-damper (the contact's own
/// stiffness, the stick damping) holds the tooth point to an anchor on the pulley; it
/// slips when the stick spring's force reaches mu F, the anchor then following the point
/// at the limit, and sticks again when the anchor stops (the slip less the limit's own
/// rate of change: a point whose normal force falls slips on while it stands), re-anchored
/// just inside the limit so the force stays continuous and its next limit is seen (unless
/// F is 0: it then slips on with no force). Both changes are root functions, and a new
/// mode whose root starts at or past 0 (a point arriving sliding) switches at once, at
/// the same event. (A speed
/// regularisation lets a loaded tooth creep at about the regularisation speed; on a
/// flank that creep walks the tooth out of its groove.) Modes are frozen between
/// events; only an onset, where the damper makes the force jump, restarts IDA.

#include <array>

#include "beltcore/dynamics/multibody.hpp"
#include "beltcore/spec/model_spec.hpp"  // ContactLaw

namespace beltcore {

/// Geometry of the belt element (m, in the element frame).
struct ElementGeometry {
  double pitch_m = 0.0;
  double fulcrum_offset_m = 0.0;   ///< fulcrums at x = +-pitch/2 + this
  double centroid_offset_m = 0.0;  ///< centre of mass at y = this
  double land_m = 0.0;             ///< PLD: the land at y = land
  double tooth_height_m = 0.0;     ///< tooth from y = land to land + height
  double tooth_width_m = 0.0;      ///< root width of the parabolic tooth
  double back_m = 0.0;             ///< pitch line to back: the back at y = -back
  /// The belt's pitch where the element is less than one (the land-resolved belt's tooth
  /// or land segment), m; 0: pitch_m.
  double belt_pitch_m = 0.0;
  double chain_pitch() const { return belt_pitch_m > 0.0 ? belt_pitch_m : pitch_m; }
};

/// Which face of the element meets what. kLand: a land segment of the land-resolved belt
/// (BeltModelKind::kLand) on a toothed pulley's tip land, at its two ends.
enum class ContactKind { kToothedTeeth, kPlainTeeth, kBack, kLand };

/// The pulley side of a contact (m).
struct PulleyContactGeometry {
  ContactKind kind = ContactKind::kToothedTeeth;
  int teeth = 0;                  ///< grooves (toothed)
  double land_radius_m = 0.0;     ///< toothed: circle the belt lands rest on (pulley tips)
  double flank_radius_m = 0.0;    ///< toothed: tooth-root radius of a seated element (u = 0)
  double root_radius_m = 0.0;     ///< toothed: groove bottom radius
  double surface_radius_m = 0.0;  ///< plain teeth side or back side: contact surface radius
  double backlash_m = 0.0;        ///< toothed: normal clearance of both flanks together
  /// toothed: the element carries the land points (the paper's model); false for the
  /// tooth of the land-resolved belt, whose land segments carry them (kLand).
  bool tooth_lands = true;
};

/// Contact point kinds, for outputs.
enum class ContactPoint { kLandRear, kLandFront, kTip, kFlankFront, kFlankRear, kBack, kPlainTip };
/// Their names in outputs (the onset record), in the enum's order.
inline constexpr std::array<const char*, 7> kContactPointNames = {
    "land_rear", "land_front", "tip", "flank_front", "flank_rear", "back", "plain_tip"};
static_assert(kContactPointNames.size() == static_cast<int>(ContactPoint::kPlainTip) + 1);

/// One tooth (body a) against one pulley (body b, its reference point at its centre).
class ToothPulleyContact : public ForceElementT<ToothPulleyContact> {
 public:
  static constexpr int kMaxPoints = 5;
  static constexpr int kRootsPerPoint = 2;
  /// Onset at a penetration of 1 pm rather than at exactly 0, m: a point sliding along a
  /// circle (a grazing tooth, a belt running onto a plain pulley) can have a gap of exactly
  /// 0.0 at two nearby times, which IDA refuses as a root "at and very near t"; after the
  /// onset the normal force is then at least k x 1 pm > 0.
  static constexpr double kOnsetDepth = 1e-12;
  /// A point that sticks (again) is anchored with its stick spring's force this fraction
  /// inside the Coulomb limit, so that its stick root mu N - |F_t| starts positive: a
  /// root starting at exactly 0 (the limit itself) is not seen to fall through 0, and the
  /// point then stuck on with any tangential force (five times mu N was seen on a loaded
  /// driver, its teeth climbing their flanks). The margin is also a hysteresis against
  /// crossings that the step's interpolant of the positions makes and its velocities
  /// deny (the stick root falls through 0 while its rate, -k times the slip root, rises):
  /// over the paper's 18 test cases 1e-3 took 10 times the events of 1e-2 and twice its
  /// engine time; 3e-2 takes 36 % fewer events and 15 % less engine time than 1e-2, the
  /// levels within 0.05 dB (RMS 0.02) of it.
  static constexpr double kStickMargin = 3e-2;
  /// A Coulomb limit below this (N) holds nothing: the point slips with that force (the
  /// anchor's place is known to about 1e-18 m, 1e-12 N on the stick spring).
  static constexpr double kFrictionFloor = 1e-6;
  /// Friction switches at one event at most this many times per point (each pass makes
  /// every friction root start positive or switches again).
  static constexpr int kFrictionPasses = 4;

  ToothPulleyContact(int tooth_body, int pulley_body, const ElementGeometry& element,
                     const PulleyContactGeometry& pulley, const ContactLaw& law);

  template <typename S>
  void compute(double t, const S* z, S* f) const;

  int root_count() const override { return point_count_ * kRootsPerPoint; }
  void roots(double t, const double* z, double* g) const override;
  void root_directions(int* direction) const override;
  void initialise_modes(double t, const double* z) override;
  bool update_modes(double t, const int* found, const double* z) override;
  int last_onsets(ContactOnset* out, int capacity) const override;
  /// Watched while a point is in contact or the tooth may come within the pulley's reach
  /// in `horizon_s` at twice its present speed relative to the pulley centre, plus 1 mm.
  bool windowed_roots() const override { return true; }
  bool watch_roots(const double* z, double horizon_s) const override;
  /// No point in contact, or the tooth out of the pulley's reach: no force.
  bool inert(const double* z) const override;
  bool dormant() const override;
  double dissipated_power(double t, const double* z) const override;
  /// Elastic energy of the active points (1/2 k gap^2) and of sticking points' tangential
  /// springs, J. The radial, tip and back forces derive from it; the flank force does not
  /// (it acts at the paper's point and angle of applied force, not along the flank gap's
  /// gradient), so with flanks in contact the energy is not conserved by construction.
  double potential_energy(const double* z) const override;

  /// Number of contact points of this pair and the kind of each.
  int point_count() const { return point_count_; }
  ContactPoint point_kind(int i) const { return kinds_[i]; }
  /// Normal force magnitude (N, >= 0) at each point for inputs z (point_count() values);
  /// with `elastic`, also the spring's part -k g of each (N, >= 0 in contact, with no
  /// damper: the force the tooth's deformation carries).
  void normal_forces(const double* z, double* out, double* elastic = nullptr) const;
  /// Whether point i is in contact (its current mode).
  bool active(int i) const { return active_[i]; }

 private:
  // Kinematics of point i for inputs z: gap, gap rate, normal on the tooth, application
  // point (element frame), slip velocity and its direction. Returns false when the tooth
  // is too far from the pulley for any contact.
  template <typename S>
  struct PointState;
  // The rotations of both bodies and the groove frame at the tooth root, computed once
  // per evaluation for all the points.
  template <typename S>
  struct Frames;
  /// Distance from the pulley centre within which the element's centre can touch it, m.
  double reach_m() const {
    return std::max(pulley_.land_radius_m, pulley_.surface_radius_m) + element_.pitch_m +
           element_.tooth_height_m + element_.land_m + element_.back_m;
  }
  template <typename S>
  bool near(const S* z) const;
  template <typename S>
  Frames<S> frames(const S* z) const;
  template <typename S>
  PointState<S> point_state(int i, const S* z, Frames<S>& frames) const;
  // Radial point i: its place in the element frame (ex, ey: y from the pitch line) and
  // the pulley circle it meets, m.
  void radial_point(int i, double* ex, double* ey, double* radius) const;
  // Fills frames' groove frame at the tooth root (once per evaluation).
  template <typename S>
  void groove_frame(const S* z, Frames<S>& frames) const;
  // Onset root value of an inactive point: point_state(i).gate, computing only that.
  double gate(int i, const double* z, Frames<double>& frames) const;
  // Gap of the front (side +1) or rear (-1) flank in the groove frame, m.
  template <typename S>
  S flank_gap(double side, const Frames<S>& frames) const;
  // The spring-damper law (may be negative) and the force it exerts (never pulling).
  template <typename S>
  S normal_force(const PointState<S>& st) const;
  template <typename S>
  S contact_force(const PointState<S>& st) const;
  // The load friction bears on: the contact spring's force max(0, -k g), N.
  template <typename S>
  S friction_load(const PointState<S>& st) const;
  // Whether a load holds anything: its Coulomb limit above kFrictionFloor.
  bool holds(double load) const { return law_.friction_coefficient * load > kFrictionFloor; }
  template <typename S>
  S stick_stretch(int i, const PointState<S>& st, const S* z, const Frames<S>& frames) const;
  template <typename S>
  S stick_force(int i, const PointState<S>& st, const S* z, const Frames<S>& frames) const;
  void anchor_at(int i, const double* z, double stretch, const PointState<double>& st,
                 const Frames<double>& frames);
  // Root of a slipping point: falls through 0 when its stick anchor stops (m/s).
  double slip_root(int i, const PointState<double>& st, double load) const;
  // Friction root of active point i in its mode: stick (N) or slip (m/s).
  double friction_root(int i, const PointState<double>& st, const double* z,
                       const Frames<double>& frames) const;
  // Switches point i from stick to slip or back, the force continuous (kStickMargin).
  void switch_friction(int i, const double* z, Frames<double>& frames);
  // Switches the active points whose friction roots start at or past 0 (see the .cpp).
  void settle_friction(const double* z, Frames<double>& frames);

  ElementGeometry element_;
  PulleyContactGeometry pulley_;
  ContactLaw law_;
  int point_count_ = 0;
  std::array<ContactPoint, kMaxPoints> kinds_{};
  std::array<bool, kMaxPoints> active_{};
  std::array<int, kMaxPoints> friction_mode_{};       // 0 stick, +1 / -1 slipping that way
  std::array<Eigen::Vector2d, kMaxPoints> anchor_{};  // stick anchors, pulley frame (m)
  // The points that came into contact at the last update_modes.
  int onset_count_ = 0;
  std::array<ContactOnset, kMaxPoints> onsets_{};
  // Flank constants: cosines and sines of the force and flank angles, and the flank
  // force's point (half width at the point of applied force, its height h above the land).
  double force_cos_ = 1.0, force_sin_ = 0.0, flank_cos_ = 1.0, flank_sin_ = 0.0;
  double flank_half_width_m_ = 0.0, flank_height_m_ = 0.0;
};

}  // namespace beltcore
