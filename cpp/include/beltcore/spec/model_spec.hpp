#pragma once
/// The resolved model spec: what the C++ core consumes.
///
/// Python owns the user's configuration (TOML, mm, r/min, defaults, built-in layouts)
/// and resolves it into this one SI structure; `beltcore spec CONFIG` writes it as JSON
/// and `beltcore-sim` reads it back. Every field is required in the JSON form: defaults
/// live in the user configuration only, so no setting is defined twice.
/// Units are SI throughout and named in each field.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace beltcore {

/// Most teeth a belt or a toothed pulley may have: far beyond any timing belt drive, and
/// the integer range the spec reader accepts (the configuration's MAX_TEETH).
inline constexpr int kMaxTeeth = 10000;
/// Highest order of a drive or load harmonic (the configuration's MAX_HARMONIC_ORDER).
inline constexpr int kMaxHarmonicOrder = 1000;

/// Upper bounds of the spec's decimals, SI, checked by validate(): far beyond any timing belt
/// drive, low enough that no product of them overflows. The configuration's bounds
/// (python/beltcore/config.py, MAX_*) are these in the user's units, read through the
/// bindings (beltcore._core.SPEC_LIMITS).
inline constexpr double kMaxSectionM = 0.1;       ///< pitch, tooth and section sizes, m
inline constexpr double kMaxLengthM = 10.0;       ///< a diameter, a slide's travel, a spacing, m
inline constexpr double kMaxCoordinateM = 100.0;  ///< a point's distance from the origin, m
inline constexpr double kMaxBeltWidthM = 1.0;     ///< belt width, m
inline constexpr double kMaxMassPerLengthKgPerM = 100.0;         ///< belt mass per metre, kg/m
inline constexpr double kMaxSpeedRadPerS = 1.0e5 * M_PI / 30.0;  ///< 1e5 r/min, rad/s
inline constexpr double kMaxTorqueNM = 1.0e6;                    ///< load torque, N m
inline constexpr double kMaxTensionN = 1.0e6;                    ///< preload, N
inline constexpr double kMaxStiffness = 1.0e12;  ///< contact stiffnesses N/m, cord stiffness N
/// Translational dampings (the configuration's 1e6 N s/mm), N s/m.
inline constexpr double kMaxDampingNSPerM = 1.0e9;
/// Bending stiffness N m/rad and bending damping N m s/rad (the configuration's 1e6
/// N mm/deg and N mm s/deg are 5.7e4).
inline constexpr double kMaxRotationalCoefficient = 1.0e5;
inline constexpr double kMaxInertiaKgM2 = 1.0e6;  ///< pulley inertia, kg m^2
inline constexpr double kMaxFrictionCoefficient = 10.0;
inline constexpr double kMaxFrequencyHz = 1.0e6;             ///< analysis frequencies, Hz
inline constexpr double kMaxSampleRateHz = 1.0e7;            ///< output sample rate, Hz
inline constexpr double kMaxRevolutions = 1.0e6;             ///< settle and record revolutions
inline constexpr double kMaxPhaseRad = 1.0e6;                ///< a harmonic's phase, rad
inline constexpr double kMaxDirection = 1.0e6;               ///< a slide direction's components
inline constexpr double kMaxAbsoluteToleranceM = 1.0;        ///< IDA atol on positions, m
inline constexpr double kMaxVelocityToleranceMPerS = 1.0e3;  ///< IDA atol on velocities, m/s
/// The resource limits' own upper bounds (SimulationSpec::memory_limit_mb, step_limit).
inline constexpr double kMaxMemoryLimitMb = 1.0e9;
inline constexpr double kMaxStepLimitCount = 1.0e15;
/// Default resource limits (the configuration's defaults of the same keys).
inline constexpr double kDefaultMemoryLimitMb = 4096.0;
inline constexpr double kDefaultStepLimit = 1.0e6;

/// Tooth profile families. Only the parabolic one (paper Table 1) has mass properties.
enum class ToothProfile { kParabolic };

/// The belt: cross-section and cord. JSON object "belt".
/// How the belt is modelled (BeltSpec::model).
///  - kPaper: the paper's chain, one rigid element per pitch, spring-dampers at a hinge
///    (the fulcrum) between elements;
///  - kLand: the land resolved: per pitch a rigid tooth over its root width on the cord
///    and the cord over the land as `land_segments` rigid segments, all joined by the
///    cord's axial spring and by bending springs whose stiffness is the land's EI over
///    each hinge's share of the land (belt_model.hpp).
enum class BeltModelKind { kPaper, kLand };
/// Most rigid segments per land (BeltSpec::land_segments): 32 lets a convergence study
/// double the resolution twice from the default 8.
inline constexpr int kMaxLandSegments = 32;
/// The largest bending loss factor accepted: a rubber's tan(delta) stays below about 1
/// outside its glass transition, and 2 leaves room for a compound measured near it.
inline constexpr double kMaxLossFactor = 2.0;

struct BeltSpec {
  int teeth = 0;                ///< number of belt teeth, 3..kMaxTeeth
  double pitch_m = 0.0;         ///< tooth pitch on the pitch (cord) line, m
  double width_m = 0.0;         ///< belt width, m
  double tooth_height_m = 0.0;  ///< tooth height from land to tip, m
  double tooth_width_m = 0.0;   ///< tooth width at its root, m
  ToothProfile profile = ToothProfile::kParabolic;
  double mass_per_length_kg_per_m = 0.0;   ///< mass per metre of belt, kg/m
  double cord_stiffness_n = 0.0;           ///< cord EA, N per unit strain
  double pitch_line_to_back_m = 0.0;       ///< pitch line to belt back, m
  double pitch_line_differential_m = 0.0;  ///< PLD: pitch line to belt land, m
  /// Rotational stiffness at each fulcrum (paper: "bending stiffness"), N m/rad.
  double bending_stiffness_n_m_per_rad = 0.0;
  /// Rotational damping at each fulcrum (paper: "bending damping"), N m s/rad.
  double bending_damping_n_m_s_per_rad = 0.0;
  /// Axial (and shear) damping of the cord at each fulcrum, N s/m.
  double cord_damping_n_s_per_m = 0.0;
  /// Fulcrums at x = +-pitch/2 + this along the pitch line from the tooth centre, m.
  double fulcrum_offset_m = 0.0;
  /// The belt model (JSON "model": "paper" or "land", default "paper").
  BeltModelKind model = BeltModelKind::kPaper;
  /// kLand: rigid segments per land (JSON "land_segments", default 8, 1..32: chosen by
  /// convergence, docs/land-model-measured.md).
  int land_segments = 8;
  /// The tension at which the belt's pitch is pitch_m, N (JSON "measuring_tension_n",
  /// default 0): a belt's pitch length is stated at the test force of its length
  /// measurement, and the pulleys' grooves fit that pitch. Unstretched the belt is shorter
  /// (free_pitch_m); 0 makes pitch_m the unstretched pitch (the paper's model).
  double measuring_tension_n = 0.0;
  /// The belt's bending loss factor eta (tan delta of the bending, JSON
  /// "bending_loss_factor", default 0: absent). When set it replaces
  /// bending_damping_n_m_s_per_rad (which must then be 0) by the viscous coefficient that
  /// dissipates a material of loss factor eta's energy per cycle at the meshing frequency:
  /// eta k / (2 pi f_mesh), k the bending stiffness (bending_damping_at()).
  double bending_loss_factor = 0.0;
};

/// The bending damping the hinges carry, N m s/rad: bending_damping_n_m_s_per_rad, or with a
/// loss factor eta, eta k / (2 pi f), f the meshing frequency (belt speed / pitch, Hz; a
/// loss factor needs f > 0). A material whose loss per cycle is eta times 2 pi its stored
/// energy at every frequency (hysteretic) loses as much at f.
inline double bending_damping_at(const BeltSpec& belt, double meshing_frequency_hz) {
  if (belt.bending_loss_factor == 0.0) return belt.bending_damping_n_m_s_per_rad;
  return belt.bending_loss_factor * belt.bending_stiffness_n_m_per_rad /
         (2.0 * M_PI * meshing_frequency_hz);
}

/// The other way round: the hinges' damping c (N m s/rad) as a material's loss factor at
/// `frequency_hz`, c 2 pi f / k (0 without bending stiffness).
inline double bending_loss_factor_of(const BeltSpec& belt, double damping_n_m_s_per_rad,
                                     double frequency_hz) {
  const double k = belt.bending_stiffness_n_m_per_rad;
  return k > 0.0 ? damping_n_m_s_per_rad * 2.0 * M_PI * frequency_hz / k : 0.0;
}

/// The belt's unstretched pitch, m: pitch_m shortened by the cord's strain at the
/// measuring tension (exactly pitch_m when it is 0). The chain is built from it; the
/// pulleys' geometry from pitch_m.
inline double free_pitch_m(const BeltSpec& belt) {
  return belt.pitch_m / (1.0 + belt.measuring_tension_n / belt.cord_stiffness_n);
}

/// One harmonic of a drive or load, in the pulley's own rotation angle theta:
/// amplitude cos(order theta + phase).
struct Harmonic {
  int order = 1;           ///< 1..kMaxHarmonicOrder
  double amplitude = 0.0;  ///< rad/s for a speed drive, N m for a load torque
  double phase_rad = 0.0;
};

/// Which face of the belt wraps a pulley.
enum class PulleySide { kTeeth, kBack };

/// How a pulley's centre may move when the preload is set.
enum class MountKind { kFixed, kSlide, kEccentric };

/// A pulley, idler or sprocket. JSON array "pulley", in the order the belt runs.
struct PulleySpec {
  std::string name;         ///< unique name, without control characters
  int teeth = 0;            ///< grooves of a toothed pulley; 0 for a plain one
  double diameter_m = 0.0;  ///< plain pulley outer diameter, m (0 if toothed)
  PulleySide side = PulleySide::kTeeth;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();  ///< nominal centre, m
  /// Kinematic drive speed, rad/s, in the belt's running sense; empty if not driven.
  std::optional<double> drive_speed_rad_per_s;
  double load_torque_n_m = 0.0;           ///< resisting torque absorbed from the belt, N m
  std::vector<Harmonic> drive_harmonics;  ///< speed drive fluctuation (up to 5), rad/s
  std::vector<Harmonic> load_harmonics;   ///< load torque fluctuation (up to 5), N m
  double inertia_kg_m2 = 0.0;             ///< rotary inertia about the axle (free pulleys), kg m^2
  double tip_land_m = 0.0;                ///< tooth thickness on the pitch circle (paper eq. 1), m
  MountKind mount = MountKind::kFixed;
  /// Slide mount: unit-free direction of travel; zero means "along the hub load".
  Eigen::Vector2d slide_direction = Eigen::Vector2d::Zero();
  double slide_travel_m = 0.0;  ///< slide mount: travel either way from center_m, m
  Eigen::Vector2d eccentric_pivot_m = Eigen::Vector2d::Zero();  ///< eccentric pivot, m
  double eccentric_radius_m = 0.0;                              ///< eccentric throw, m

  bool toothed() const { return teeth > 0; }
};

/// Static preload. JSON object "preload".
struct PreloadSpec {
  double tension_n = 0.0;  ///< installation (static, unloaded) span tension, N
  std::string adjust;      ///< pulley moved to reach tension_n; empty: geometry decides
};

/// Contact force laws (SI), as the contact elements take them (dynamics/tooth_contact.hpp):
/// the spec's contact parameters but the groove geometry's.
struct ContactLaw {
  double flank_stiffness_n_per_m = 0.0;  ///< belt tooth flank vs groove flank, N/m
  double flank_damping_n_s_per_m = 0.0;  ///< N s/m
  /// Belt land on pulley tip, tooth tip on groove bottom, per contact point, N/m
  double radial_stiffness_n_per_m = 0.0;
  double radial_damping_n_s_per_m = 0.0;  ///< paper: "radial damping", N s/m
  double back_stiffness_n_per_m = 0.0;    ///< belt back on idlers; teeth on plain pulleys, N/m
  double back_damping_n_s_per_m = 0.0;    ///< paper: "back damping", N s/m
  double friction_coefficient = 0.0;      ///< Coulomb, all contacts
  /// Tangential damping of a sticking contact (its spring has the normal stiffness), N s/m
  double stick_damping_n_s_per_m = 0.0;
  /// Penetration over which the normal damping ramps in from 0, m (0: the paper's linear
  /// spring-damper, whose force jumps by -c g' at onset and restarts the integrator)
  double damping_ramp_m = 0.0;
  double force_height_m = 0.0;   ///< paper: "point of applied force", above the land, m
  double force_angle_rad = 0.0;  ///< paper: "angle of applied force", rad
  double flank_angle_rad = 0.0;  ///< groove flank inclination from radial, rad (gap geometry)
};

/// Contact force laws and groove geometry. JSON object "contact": the keys of
/// kContactParameters.
struct ContactSpec : ContactLaw {
  double backlash_m = 0.0;       ///< normal flank clearance of a seated tooth, both sides, m
  double tip_clearance_m = 0.0;  ///< groove depth minus tooth height, m
};

/// The range validate() holds a contact parameter to.
enum class ContactRule {
  kPositiveAtMost,        ///< (0, max]
  kNonNegativeAtMost,     ///< [0, max]
  kOnTooth,               ///< [0, belt.tooth_height_m]; max bounds the configuration's key
  kQuarterTurnFromZero,   ///< [0, pi/2) (max: pi/2)
  kQuarterTurnAboveZero,  ///< (0, pi/2) (max: pi/2)
};

/// One contact parameter, described once: the spec's JSON key (SI, its unit in its name),
/// the member holding it, its range, and the configuration's [contact] key (its unit in
/// its name) with that unit in SI, its default (in that unit) and its description. The
/// configuration (python/beltcore/config.py, ContactConfig) takes its defaults, bounds and
/// descriptions from here (beltcore._core.contact_parameters()).
struct ContactParameter {
  const char* key;
  double ContactSpec::*member;
  ContactRule rule;
  double max;  ///< upper bound, SI
  const char* config_key;
  /// The configuration's unit in SI: a value v of config_key resolves to v times this
  /// (degrees: math.radians(v)).
  double config_unit;
  double config_default;  ///< in the configuration's unit
  const char* description;
};

/// The contact parameters, in the order validate() checks them.
inline constexpr std::array<ContactParameter, 14> kContactParameters{{
    {"flank_stiffness_n_per_m", &ContactSpec::flank_stiffness_n_per_m, ContactRule::kPositiveAtMost,
     kMaxStiffness, "flank_stiffness_n_per_m", 1.0, 5.0e5,
     "Belt tooth flank vs groove flank, N/m. Estimate (tooth shear stiffness, physics "
     "reference)."},
    {"flank_damping_n_s_per_m", &ContactSpec::flank_damping_n_s_per_m,
     ContactRule::kNonNegativeAtMost, kMaxDampingNSPerM, "flank_damping_ns_per_m", 1.0, 50.0,
     "Flank contact damping, N s/m. Estimate."},
    {"radial_stiffness_n_per_m", &ContactSpec::radial_stiffness_n_per_m,
     ContactRule::kPositiveAtMost, kMaxStiffness, "radial_stiffness_n_per_m", 1.0, 1.0e6,
     "Belt land on pulley tooth tip and tooth tip on groove bottom, N/m per contact point of "
     "the paper's element (two land points a pitch; the land-resolved belt shares them out "
     "to its segments by length, so that a pitch seats as deep at any resolution). "
     "Estimate."},
    {"radial_damping_n_s_per_m", &ContactSpec::radial_damping_n_s_per_m,
     ContactRule::kNonNegativeAtMost, kMaxDampingNSPerM, "radial_damping_ns_per_mm", 1e3, 1.0,
     "Paper's radial damping, N s/mm, per contact point as the radial stiffness. Paper "
     "Table 6: 1.0."},
    {"back_stiffness_n_per_m", &ContactSpec::back_stiffness_n_per_m, ContactRule::kPositiveAtMost,
     kMaxStiffness, "back_stiffness_n_per_m", 1.0, 1.0e6,
     "Belt back on idlers (and teeth on plain pulleys), N/m per contact point of the "
     "paper's element (two back points a pitch; the land-resolved belt shares them out to "
     "its links by length). Estimate."},
    {"back_damping_n_s_per_m", &ContactSpec::back_damping_n_s_per_m,
     ContactRule::kNonNegativeAtMost, kMaxDampingNSPerM, "back_damping_ns_per_mm", 1e3, 0.49,
     "Paper's back damping, N s/mm, per contact point as the back stiffness. Paper Table "
     "6: 0.49."},
    {"friction_coefficient", &ContactSpec::friction_coefficient, ContactRule::kNonNegativeAtMost,
     kMaxFrictionCoefficient, "friction_coefficient", 1.0, 0.3,
     "Coulomb friction, nylon facing on steel (catalogue 0.2-0.4); sticking contacts hold "
     "elastically with the contact's own stiffness, without creep."},
    {"stick_damping_n_s_per_m", &ContactSpec::stick_damping_n_s_per_m,
     ContactRule::kNonNegativeAtMost, kMaxDampingNSPerM, "stick_damping_ns_per_mm", 1e3, 0.1,
     "Tangential damping of a sticking contact, N s/mm. Estimate: about critical for one "
     "tooth on the stick spring (2 sqrt(k m) = 0.09 N s/mm at 1e6 N/m, 2 g). Higher values "
     "make sticking teeth chatter between stick and slip under small vibrations."},
    {"damping_ramp_m", &ContactSpec::damping_ramp_m, ContactRule::kNonNegativeAtMost, kMaxSectionM,
     "damping_ramp_mm", 1e-3, 0.01,
     "Penetration over which the contact damping ramps in from zero, mm, as in ADAMS' "
     "IMPACT function (the code the paper used): the damping coefficient is STEP(x, 0, 0, "
     "d, c), a cubic from 0 at contact to its full value at this penetration, so the "
     "contact force is continuous at onset and the integrator need not restart there. 0 is "
     "the paper's linear spring-damper, whose force jumps at onset. Over the paper's 18 "
     "test cases 0.01 takes fewer steps than 0, its levels at least as "
     "close to a run with every tolerance ten times tighter (docs/solver-options.md)."},
    {"force_height_m", &ContactSpec::force_height_m, ContactRule::kOnTooth, kMaxSectionM,
     "point_of_applied_force_mm", 1e-3, 1.44,
     "Height of the flank force above the land, mm. Paper: 1.44."},
    {"force_angle_rad", &ContactSpec::force_angle_rad, ContactRule::kQuarterTurnFromZero,
     0.5 * M_PI, "angle_of_applied_force_rad", 1.0, 0.175,
     "Inclination of the flank force from the circumferential direction, rad. Paper: "
     "0.175."},
    {"flank_angle_rad", &ContactSpec::flank_angle_rad, ContactRule::kQuarterTurnAboveZero,
     0.5 * M_PI, "flank_angle_deg", M_PI / 180.0, 20.0,
     "Inclination of the groove flanks from the radial direction, deg (trapezoidal "
     "grooves: 40 deg included). Estimate. It sets how a seated tooth's flank gap closes as "
     "the tooth rises; the paper's angle of applied force sets the force."},
    {"backlash_m", &ContactSpec::backlash_m, ContactRule::kNonNegativeAtMost, kMaxSectionM,
     "backlash_mm", 1e-3, 0.2,
     "Normal flank clearance of a seated tooth, both flanks together, mm. Estimate."},
    {"tip_clearance_m", &ContactSpec::tip_clearance_m, ContactRule::kNonNegativeAtMost,
     kMaxSectionM, "tip_clearance_mm", 1e-3, 0.2, "Groove depth minus tooth height, mm. Estimate."},
}};

/// Longest integration step a spec may ask for, s, defined here alone: the contact roots the
/// integrator watches are chosen afresh this often (kRootRefreshInterval of
/// dynamics/multibody.hpp is this), and the configuration's simulation.max_step_us is held
/// to it (beltcore._core.SPEC_LIMITS["max_step_s"]).
inline constexpr double kMaxStepLimit = 50e-6;

/// Integration and output. JSON object "simulation".
struct SimulationSpec {
  double settle_revolutions = 0.0;          ///< of the driving pulley, discarded transient
  double record_revolutions = 0.0;          ///< of the driving pulley, recorded
  double sample_rate_hz = 0.0;              ///< output grid
  double relative_tolerance = 0.0;          ///< IDA rtol
  double absolute_tolerance_m = 0.0;        ///< IDA atol on positions (rotations: per pitch), m
  double velocity_tolerance_m_per_s = 0.0;  ///< IDA atol on velocities, m/s
  int max_order = 2;                        ///< BDF order limit (2: A-stable for the stiff cord)
  double max_step_s = 0.0;                  ///< longest integration step, s
  /// Relative change of IDA's cj (leading BDF coefficient / step) up to which the
  /// iteration matrix and its factorisation are kept (IDASetDeltaCjLSetup), in (0, 1)
  double jacobian_cj_change = 0.5;
  /// IDA keeps its step unless the error estimate allows one at least this many times
  /// longer (IDASetEtaFixedStepBounds' upper bound; IDA's own 2), >= 1
  double min_step_growth = 1.5;
  /// Most memory the run's recorded results may take, MB (1e6 bytes): validate() refuses a
  /// spec whose estimate (estimate_run_size) is larger. JSON "memory_limit_mb", optional.
  double memory_limit_mb = kDefaultMemoryLimitMb;
  /// Most integration steps a run may expect (its simulated time over max_step_s, the
  /// fewest IDA can take): validate() refuses more. JSON "step_limit", optional.
  double step_limit = kDefaultStepLimit;
  /// Engine option, not read from a spec file: refresh the iteration matrix for a new cj
  /// from the last element derivatives (IntegratorOptions::reuse_jacobian).
  bool reuse_jacobian = true;
  /// Where the belt sits at the start: its first tooth's rear hinge this far along the
  /// path from the path's start on the first pulley, m, 0 to one pitch (JSON
  /// "belt_offset_m", optional). The chain's phase on the pulleys: the static tension of
  /// a fixed-centre drive and the run's start depend on it (docs/tension.md).
  double belt_offset_m = 0.0;
};

/// Span sampling and acoustic analysis. JSON object "acoustics".
struct AcousticsSpec {
  double probe_spacing_m = 4e-3;  ///< probes along each free span's static line, m
  /// Frequencies at which probe amplitudes are computed (resolved by the configuration:
  /// the meshing frequency, harmonics, span modes or a list), Hz.
  std::vector<double> analysis_frequencies_hz;
};

/// The whole resolved drive.
struct ModelSpec {
  BeltSpec belt;
  std::vector<PulleySpec> pulleys;
  PreloadSpec preload;
  ContactSpec contact;
  AcousticsSpec acoustics;
  SimulationSpec simulation;
};

/// What a run of the spec will take, estimated before it starts.
struct RunSize {
  double samples = 0.0;         ///< recorded output samples
  double probes = 0.0;          ///< span probes, at most (the belt's length over the probe spacing)
  double memory_mb = 0.0;       ///< the recorded results in memory, MB (1e6 bytes)
  double simulated_s = 0.0;     ///< settle and record time, s
  double expected_steps = 0.0;  ///< the fewest integration steps: simulated_s / max_step_s
};

/// The size of a run of `spec` (a driving speed of 0 records nothing: all zeros). The
/// memory counts every dataset recorded per sample: the teeth's state, contact forces and
/// pulleys, cord forces (samples x teeth x 101 bytes), the links' state of the land model,
/// the pulleys' (samples x pulleys x 40 bytes) and the span probes' displacement and
/// velocity (samples x probes x 16 bytes).
RunSize estimate_run_size(const ModelSpec& spec);

/// Checks every invariant of the spec (ranges, names, references, exactly one
/// driven pulley) and that the run fits simulation.memory_limit_mb and
/// simulation.step_limit. Throws InputError naming the spec key ("pulley[2].diameter_m").
void validate(const ModelSpec& spec);

/// Index of the pulley named `name`, or -1.
int find_pulley(const ModelSpec& spec, const std::string& name);

/// Index of the (single) kinematically driven pulley. Precondition: validate() passed.
int driver_index(const ModelSpec& spec);

/// Parses a spec from JSON and validates it. Unknown and missing keys are errors
/// (InputError with the key path); integers are read as 64-bit and range-checked.
ModelSpec spec_from_json(const nlohmann::json& json);
/// Deepest nesting of arrays and objects spec_from_json_text reads (a spec nests 4 deep).
inline constexpr int kMaxJsonDepth = 64;
/// spec_from_json on JSON text. The non-JSON numbers NaN, Infinity and -Infinity, and
/// numbers too large for a double (1e400), are refused naming their key ("must be finite");
/// text nested deeper than kMaxJsonDepth is refused before it is parsed.
ModelSpec spec_from_json_text(const std::string& text);
/// The JSON value of spec text, as spec_from_json_text reads it (non-finite numbers marked
/// for the reader, the depth checked), for a caller that edits it before spec_from_json.
/// Throws InputError for text that is not JSON.
nlohmann::json parse_spec_json(const std::string& text);

/// Serialises a spec to JSON (the inverse of spec_from_json).
nlohmann::json spec_to_json(const ModelSpec& spec);

}  // namespace beltcore
