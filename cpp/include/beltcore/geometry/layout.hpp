#pragma once
/// Layout geometry stage: from the model spec to the static drive a designer checks
/// before running dynamics (belt path, preload, span tensions and modes, meshing).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "beltcore/geometry/belt_path.hpp"
#include "beltcore/geometry/tooth_section.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace beltcore {

/// Number of span modes reported.
constexpr int kSpanModes = 10;

/// One pulley of the solved layout.
struct PulleyLayout {
  std::string name;
  int teeth = 0;  ///< 0 for a plain pulley
  PulleySide side = PulleySide::kTeeth;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();  ///< solved centre, m
  double pitch_diameter_m = 0.0;                       ///< toothed: z p / pi; plain: 0
  double outer_radius_m = 0.0;                         ///< physical radius of the pulley body, m
  double path_radius_m = 0.0;                          ///< radius of the belt pitch line on it, m
  double wrap_rad = 0.0;                               ///< contact arc, rad
  /// Teeth in mesh, wrap z / (2 pi); only for a toothed pulley wrapped by the teeth.
  std::optional<double> teeth_in_mesh;
  double speed_rad_per_s = 0.0;  ///< mean angular speed, rad/s
  /// Paper eq. 1 impact velocity; only for a toothed pulley wrapped by the teeth. m/s.
  std::optional<double> impact_velocity_m_per_s;
  double load_torque_n_m = 0.0;  ///< absorbed (driver: negative, delivered), N m
  double hub_load_n = 0.0;       ///< magnitude of the static belt force on the hub, N
};

/// One free span of the solved layout (leaves pulley `from`, arrives on `to`).
struct SpanLayout {
  int from = 0;
  int to = 0;
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d end_m = Eigen::Vector2d::Zero();
  double length_m = 0.0;
  double tension_n = 0.0;                     ///< quasi-static running tension, N
  std::vector<double> frequencies_hz;         ///< (kSpanModes) stationary string, paper eq. 2
  std::vector<double> frequencies_moving_hz;  ///< (kSpanModes) moving string at belt speed
  double critical_speed_m_per_s = 0.0;        ///< sqrt(T / rho)
};

/// The span mode nearest a forcing frequency (any order: f_n = n f_1 for a string).
struct Resonance {
  int span = 0;                       ///< index into LayoutReport::spans
  int mode = 0;                       ///< 1-based
  double mode_frequency_hz = 0.0;     ///< moving-string frequency of that mode
  double forcing_frequency_hz = 0.0;  ///< the meshing frequency
  double separation_percent = 0.0;    ///< (mode - forcing) / forcing x 100
};

/// The preload solve, when a pulley was moved to reach it.
struct PreloadAdjustment {
  int pulley = -1;  ///< index of the moved pulley
  Eigen::Vector2d nominal_center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d solved_center_m = Eigen::Vector2d::Zero();
  double travel = 0.0;  ///< slide: offset along the direction, m; eccentric: angle, rad
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();  ///< slide direction used (unit)
};

/// The layout report (SI).
struct LayoutReport {
  double belt_length_m = 0.0;      ///< unstretched pitch length: teeth x pitch
  double path_length_m = 0.0;      ///< pitch-line length of the (stretched) path
  double strain = 0.0;             ///< (path - belt) / belt
  double preload_tension_n = 0.0;  ///< static unloaded tension, N: EA (L + B - N p) / (N p)
  /// Belt the bending stiffness takes at the arrivals and departures at that tension, B, m
  /// (the belt leaves each pulley along the elastica, not at the string's tangent point).
  double bending_length_m = 0.0;
  /// The static tension of a string belt (no bending stiffness) on this path, EA x strain, N.
  double string_tension_n = 0.0;
  double belt_speed_m_per_s = 0.0;
  double meshing_frequency_hz = 0.0;  ///< belt speed / pitch = z n / 60 on any toothed pulley
  /// The hinges' bending damping, N m s/rad: the belt's, or its loss factor's equivalent at
  /// the meshing frequency (bending_damping_at()).
  double bending_damping_n_m_s_per_rad = 0.0;
  /// That damping as a material's loss factor at the meshing frequency, c 2 pi f / k (the
  /// bending loss factor when one is set; 0 without bending stiffness or speed).
  double bending_loss_factor_at_meshing = 0.0;
  int driver = 0;  ///< index of the speed-driven pulley
  std::vector<PulleyLayout> pulleys;
  std::vector<SpanLayout> spans;
  std::vector<Resonance> resonances;  ///< one per span, nearest mode to the meshing frequency
  std::optional<PreloadAdjustment> adjustment;
  ToothSection tooth;
  std::vector<std::string> warnings;
};

/// Runs the layout stage. Throws InputError for an infeasible layout: overlapping
/// pulleys, no tangent, a span through a pulley, a wrap below 1 degree, a path that does
/// not close, a slack belt, no preload solution in the adjuster's range, or a bending loss
/// factor on a belt that does not move.
LayoutReport analyze_layout(const ModelSpec& spec);

/// Centre of an adjustable pulley at travel q along its mount: slide, centre + q d
/// (d = the unit direction used by the preload solve); eccentric, pivot + e (cos q, sin q).
Eigen::Vector2d adjusted_center(const PulleySpec& pulley, const Eigen::Vector2d& direction,
                                double travel);

/// Radial compression of the belt where it seats on pulley `pulley` at tension
/// `tension_n` (N), m: the contact springs' give under the wrap pressure of one element
/// of chord `chord_m` (m). Toothed pulleys wrapped by the teeth: the two land points,
/// T tan(pi / z) / k_radial; back-side pulleys: the back at both fulcrums,
/// T sin(a) / k_back; teeth on a plain pulley: the tip, 2 T sin(a) / k_back, with a the
/// chord's half-angle on the pitch-line circle.
double seat_compression_m(const ModelSpec& spec, int pulley, double tension_n, double chord_m);

/// Belt a beam of bending stiffness EI takes at one arrival or departure of a pulley
/// of radius `radius_m` (m) against the string path, m, for its detachment angle
/// `detachment_rad` (sin(theta0 / 2) = sqrt(EI / T) / (2 R), or half the wrap where
/// that is shorter): the planar elastica's exact form (docs/tension.md).
double elastica_departure_length(double radius_m, double detachment_rad);

/// The same for the paper's hinge chain (links of `pitch_m`, hinge springs EI / p, EI
/// `bending_stiffness_n_m2`) seated on a circle of its hinges of radius `radius_m`, at
/// tension `tension_n`, m: the mean over the chain's phase on the pulley of what its
/// stiffness takes against the same chain without it (docs/tension.md).
double chain_departure_length(double radius_m, double pitch_m, double bending_stiffness_n_m2,
                              double tension_n);

/// Radius of the belt's pitch line where it wraps the pulley, m: the pitch radius z p /
/// (2 pi) of a toothed pulley on the teeth side, the outer radius plus the pitch line to
/// back on the back side, the radius plus tooth height and PLD of a plain one on the teeth.
double wrap_radius_m(const BeltSpec& belt, const PulleySpec& pulley);

/// Path circles of the spec's pulleys with the given centres (pitch-line radius and
/// sense from size and side).
std::vector<PathCircle> path_circles(const ModelSpec& spec,
                                     const std::vector<Eigen::Vector2d>& centers);

}  // namespace beltcore
