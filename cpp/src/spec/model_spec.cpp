#include "beltcore/spec/model_spec.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "beltcore/common/error.hpp"

namespace beltcore {

using nlohmann::json;

namespace {

// A number JSON cannot hold (NaN, Infinity, -Infinity, 1e400) is carried through the parse
// as a string with this prefix and the text as written, so the reader can name its key.
constexpr const char* kNonFinite = "\x01non-finite:";

bool is_non_finite(const json& value) {
  return value.is_string() && value.get_ref<const std::string&>().rfind(kNonFinite, 0) == 0;
}

// A value as an error message shows it: JSON text, non-finite numbers as written.
std::string show(const json& value) {
  if (is_non_finite(value)) {
    return value.get_ref<const std::string&>().substr(std::char_traits<char>::length(kNonFinite));
  }
  if (value.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < value.size(); ++i) out += (i ? "," : "") + show(value[i]);
    return out + "]";
  }
  return value.dump();
}

// JSON text with each non-finite number outside strings replaced by a kNonFinite string.
// Refuses text whose arrays and objects nest deeper than kMaxJsonDepth: the parsed value
// would be walked by recursive code (the reader, dump(), the destructor), whose stack a
// 100,000-deep array overflows.
std::string mark_non_finite(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  int depth = 0;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      ++i;
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw InputError("", "model spec nests arrays and objects deeper than " +
                                 std::to_string(kMaxJsonDepth) + " levels (a spec has 4)");
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
    // A token: NaN, Infinity, -Infinity, or a number that overflows a double.
    std::size_t end = i;
    while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) ||
                                 text[end] == '-' || text[end] == '+' || text[end] == '.')) {
      ++end;
    }
    if (end == i) {
      out += c;
      ++i;
      continue;
    }
    const std::string token = text.substr(i, end - i);
    bool non_finite = token == "NaN" || token == "Infinity" || token == "-Infinity";
    if (!non_finite && (std::isdigit(static_cast<unsigned char>(token[0])) || token[0] == '-')) {
      non_finite = !std::isfinite(std::strtod(token.c_str(), nullptr));
    }
    out += non_finite ? json(kNonFinite + token).dump() : token;
    i = end;
  }
  return out;
}

// Reads one JSON object strictly: every key asked for must be present with the right
// type, and finish() rejects keys nobody asked for.
class ObjectReader {
 public:
  ObjectReader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw InputError(path_, "must be a JSON object", object_.dump());
  }

  const json& at(const std::string& key) {
    seen_.insert(key);
    auto it = object_.find(key);
    if (it == object_.end()) throw InputError(key_path(key), "is required");
    return *it;
  }
  bool has(const std::string& key) const { return object_.contains(key); }

  double number(const std::string& key) {
    const json& value = at(key);
    if (is_non_finite(value)) throw InputError(key_path(key), "must be finite", show(value));
    if (!value.is_number()) throw InputError(key_path(key), "must be a number", value.dump());
    double x = value.get<double>();
    if (!std::isfinite(x)) throw InputError(key_path(key), "must be finite", format_number(x));
    return x;
  }
  std::optional<double> optional_number(const std::string& key) {
    if (at(key).is_null()) return std::nullopt;
    return number(key);
  }
  // An integer in [lo, hi], read as 64-bit so that no value wraps into the range.
  int integer(const std::string& key, int lo, int hi, const std::string& range = "") {
    const json& value = at(key);
    if (!value.is_number_integer()) {
      throw InputError(key_path(key), "must be an integer", show(value));
    }
    const bool too_large = value.is_number_unsigned()
                               ? value.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                               : value.get<std::int64_t>() > hi;
    const bool too_small = !value.is_number_unsigned() && value.get<std::int64_t>() < lo;
    if (too_large || too_small) {
      const std::string rule = !range.empty() ? range
                               : too_large    ? "must be <= " + std::to_string(hi)
                                              : "must be >= " + std::to_string(lo);
      throw InputError(key_path(key), rule, value.dump());
    }
    return static_cast<int>(value.get<std::int64_t>());
  }
  std::string text(const std::string& key) {
    const json& value = at(key);
    if (!value.is_string()) throw InputError(key_path(key), "must be a string", value.dump());
    return value.get<std::string>();
  }
  Eigen::Vector2d vec2(const std::string& key) {
    const json& value = at(key);
    if (value.is_array() && value.size() == 2 &&
        (is_non_finite(value[0]) || is_non_finite(value[1]))) {
      throw InputError(key_path(key), "must be an array of two finite numbers [x, y]", show(value));
    }
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
      throw InputError(key_path(key), "must be an array of two numbers [x, y]", value.dump());
    }
    Eigen::Vector2d v(value[0].get<double>(), value[1].get<double>());
    if (!v.allFinite()) throw InputError(key_path(key), "must be finite", value.dump());
    return v;
  }
  std::vector<double> numbers(const std::string& key) {
    const json& value = at(key);
    if (!value.is_array())
      throw InputError(key_path(key), "must be an array of numbers", value.dump());
    std::vector<double> out;
    for (const json& x : value) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) {
        throw InputError(key_path(key), "must be an array of finite numbers", show(value));
      }
      out.push_back(x.get<double>());
    }
    return out;
  }
  std::string key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  void finish() const {
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      if (!seen_.count(it.key())) throw InputError(key_path(it.key()), "unknown key");
    }
  }

 private:
  const json& object_;
  std::string path_;
  std::set<std::string> seen_;
};

template <typename Enum>
Enum parse_enum(const std::string& key, const std::string& value,
                const std::vector<std::pair<const char*, Enum>>& choices) {
  std::string names;
  for (const auto& [name, e] : choices) {
    if (value == name) return e;
    names += (names.empty() ? "" : ", ") + std::string("'") + name + "'";
  }
  throw InputError(key, "must be one of " + names, "'" + value + "'");
}

const std::vector<std::pair<const char*, ToothProfile>> kProfiles = {
    {"parabolic", ToothProfile::kParabolic}};
const std::vector<std::pair<const char*, BeltModelKind>> kBeltModels = {
    {"paper", BeltModelKind::kPaper}, {"land", BeltModelKind::kLand}};
const std::vector<std::pair<const char*, PulleySide>> kSides = {{"teeth", PulleySide::kTeeth},
                                                                {"back", PulleySide::kBack}};
const std::vector<std::pair<const char*, MountKind>> kMounts = {
    {"fixed", MountKind::kFixed},
    {"slide", MountKind::kSlide},
    {"eccentric", MountKind::kEccentric}};

template <typename Enum>
const char* enum_name(Enum e, const std::vector<std::pair<const char*, Enum>>& choices) {
  for (const auto& [name, value] : choices) {
    if (value == e) return name;
  }
  BELTCORE_DEMAND(false, "enum value without a name");
}

json vec2_json(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

std::vector<Harmonic> harmonics(const json& list, const std::string& path,
                                const std::string& amplitude_key) {
  if (!list.is_array()) throw InputError(path, "must be an array", list.dump());
  std::vector<Harmonic> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    ObjectReader r(list[i], path + "[" + std::to_string(i) + "]");
    Harmonic h;
    h.order = r.integer("order", 1, kMaxHarmonicOrder);
    h.amplitude = r.number(amplitude_key);
    h.phase_rad = r.number("phase_rad");
    r.finish();
    out.push_back(h);
  }
  return out;
}

json harmonics_json(const std::vector<Harmonic>& list, const char* amplitude_key) {
  json out = json::array();
  for (const Harmonic& h : list) {
    out.push_back({{"order", h.order}, {amplitude_key, h.amplitude}, {"phase_rad", h.phase_rad}});
  }
  return out;
}

void require_positive(const std::string& key, double value) {
  if (!(value > 0.0)) throw InputError(key, "must be > 0", format_number(value));
}
void require_non_negative(const std::string& key, double value) {
  if (!(value >= 0.0)) throw InputError(key, "must be >= 0", format_number(value));
}
void require_at_most(const std::string& key, double value, double max) {
  if (!(value <= max))
    throw InputError(key, "must be <= " + format_number(max), format_number(value));
}
// value in (0, max]
void require_positive_at_most(const std::string& key, double value, double max) {
  require_positive(key, value);
  require_at_most(key, value, max);
}
// value in [0, max]
void require_non_negative_at_most(const std::string& key, double value, double max) {
  require_non_negative(key, value);
  require_at_most(key, value, max);
}
// |value| <= max
void require_magnitude_at_most(const std::string& key, double value, double max) {
  if (!(std::abs(value) <= max)) {
    throw InputError(key, "must be in [-" + format_number(max) + ", " + format_number(max) + "]",
                     format_number(value));
  }
}
void require_point(const std::string& key, const Eigen::Vector2d& point, double max) {
  if (!(point.cwiseAbs().maxCoeff() <= max)) {
    throw InputError(
        key, "coordinates must be in [-" + format_number(max) + ", " + format_number(max) + "]",
        "[" + format_number(point.x()) + ", " + format_number(point.y()) + "]");
  }
}

// A name is shown in reports and stored in HDF5 attributes: printable text only. The
// message shows a control character as \xNN.
void require_printable(const std::string& key, const std::string& name) {
  bool printable = true;
  std::string shown;
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", u);
      shown += escaped;
      printable = false;
    } else {
      shown += c;
    }
  }
  if (!printable) throw InputError(key, "must not contain control characters", "'" + shown + "'");
}

// Refuses a run larger than the spec's resource limits, saying how large and how to lower
// it. Precondition: the spec's values are in range (validate's other checks passed).
void check_run_size(const ModelSpec& spec) {
  const SimulationSpec& sim = spec.simulation;
  const RunSize size = estimate_run_size(spec);
  if (size.memory_mb > sim.memory_limit_mb) {
    throw InputError("simulation.memory_limit_mb",
                     "the recorded results would take about " + format_number(size.memory_mb) +
                         " MB (" + format_number(size.samples) + " samples x " +
                         std::to_string(spec.belt.teeth) + " teeth, " + format_number(size.probes) +
                         " probes); lower simulation.record_revolutions or "
                         "simulation.sample_rate_hz, or raise this limit",
                     format_number(sim.memory_limit_mb));
  }
  if (size.expected_steps > sim.step_limit) {
    throw InputError("simulation.step_limit",
                     "the run would take at least " + format_number(size.expected_steps) +
                         " integration steps (" + format_number(size.simulated_s) +
                         " s simulated at steps of at most " + format_number(sim.max_step_s) +
                         " s); lower simulation.settle_revolutions or "
                         "simulation.record_revolutions, or raise this limit",
                     format_number(sim.step_limit));
  }
}

}  // namespace

RunSize estimate_run_size(const ModelSpec& spec) {
  RunSize size;
  const SimulationSpec& sim = spec.simulation;
  double speed = 0.0;
  for (const PulleySpec& p : spec.pulleys) {
    if (p.drive_speed_rad_per_s) speed = *p.drive_speed_rad_per_s;
  }
  if (!(speed > 0.0)) return size;
  const double revolution_s = 2.0 * M_PI / speed;
  // As simulate() counts them: floor(record time x rate) + 1.
  size.samples = std::floor(sim.record_revolutions * revolution_s * sim.sample_rate_hz) + 1.0;
  const double teeth = spec.belt.teeth, pulleys = static_cast<double>(spec.pulleys.size());
  size.probes = std::ceil(teeth * spec.belt.pitch_m / spec.acoustics.probe_spacing_m);
  // Bytes per sample: time and energy; per tooth 6 state, 4 contact forces, the peak force
  // and the cord force (doubles) with 4 + 1 pulley indices (bytes); per link of the land
  // model 6 state; per pulley angle, speed, torque, hub force x and y; per probe
  // displacement and velocity.
  const double links =
      spec.belt.model == BeltModelKind::kLand ? 1.0 + spec.belt.land_segments : 0.0;
  const double per_sample = 8.0 * 2.0 + teeth * (8.0 * 12.0 + 5.0) + teeth * links * 8.0 * 6.0 +
                            pulleys * 8.0 * 5.0 + size.probes * 8.0 * 2.0;
  size.memory_mb = size.samples * per_sample * 1e-6;
  size.simulated_s = (sim.settle_revolutions + sim.record_revolutions) * revolution_s;
  size.expected_steps = size.simulated_s / sim.max_step_s;
  return size;
}

void validate(const ModelSpec& spec) {
  const BeltSpec& belt = spec.belt;
  if (belt.teeth < 3) throw InputError("belt.teeth", "must be >= 3", std::to_string(belt.teeth));
  if (belt.teeth > kMaxTeeth) {
    throw InputError("belt.teeth", "must be <= " + std::to_string(kMaxTeeth),
                     std::to_string(belt.teeth));
  }
  require_positive_at_most("belt.pitch_m", belt.pitch_m, kMaxSectionM);
  require_positive_at_most("belt.width_m", belt.width_m, kMaxBeltWidthM);
  require_positive_at_most("belt.tooth_height_m", belt.tooth_height_m, kMaxSectionM);
  require_positive("belt.tooth_width_m", belt.tooth_width_m);
  if (belt.tooth_width_m >= belt.pitch_m) {
    throw InputError("belt.tooth_width_m",
                     "must be smaller than belt.pitch_m (" + format_number(belt.pitch_m) + ")",
                     format_number(belt.tooth_width_m));
  }
  require_positive_at_most("belt.mass_per_length_kg_per_m", belt.mass_per_length_kg_per_m,
                           kMaxMassPerLengthKgPerM);
  require_positive_at_most("belt.cord_stiffness_n", belt.cord_stiffness_n, kMaxStiffness);
  require_positive_at_most("belt.pitch_line_to_back_m", belt.pitch_line_to_back_m, kMaxSectionM);
  require_positive_at_most("belt.pitch_line_differential_m", belt.pitch_line_differential_m,
                           kMaxSectionM);

  require_non_negative_at_most("belt.bending_stiffness_n_m_per_rad",
                               belt.bending_stiffness_n_m_per_rad, kMaxRotationalCoefficient);
  require_non_negative_at_most("belt.bending_damping_n_m_s_per_rad",
                               belt.bending_damping_n_m_s_per_rad, kMaxRotationalCoefficient);
  require_non_negative_at_most("belt.cord_damping_n_s_per_m", belt.cord_damping_n_s_per_m,
                               kMaxDampingNSPerM);
  if (!(std::abs(belt.fulcrum_offset_m) < 0.5 * belt.pitch_m)) {
    throw InputError("belt.fulcrum_offset_m", "must lie within half a pitch of the tooth centre",
                     format_number(belt.fulcrum_offset_m));
  }

  // A pitch that takes more than 1 % of cord strain to reach is not a belt's pitch length.
  if (!(belt.measuring_tension_n >= 0.0 &&
        belt.measuring_tension_n <= 0.01 * belt.cord_stiffness_n)) {
    throw InputError("belt.measuring_tension_n",
                     "must be in [0, " + format_number(0.01 * belt.cord_stiffness_n) +
                         "] (at most 1 % of cord strain: belt.cord_stiffness_n / 100)",
                     format_number(belt.measuring_tension_n));
  }

  if (!(belt.bending_loss_factor >= 0.0 && belt.bending_loss_factor <= kMaxLossFactor)) {
    throw InputError("belt.bending_loss_factor",
                     "must be in [0, " + format_number(kMaxLossFactor) + "] (tan delta)",
                     format_number(belt.bending_loss_factor));
  }
  if (belt.bending_loss_factor > 0.0 && belt.bending_damping_n_m_s_per_rad != 0.0) {
    throw InputError("belt.bending_loss_factor",
                     "replaces belt.bending_damping_n_m_s_per_rad, which must then be 0 (is " +
                         format_number(belt.bending_damping_n_m_s_per_rad) + ")",
                     format_number(belt.bending_loss_factor));
  }

  if (belt.land_segments < 1 || belt.land_segments > kMaxLandSegments) {
    throw InputError("belt.land_segments",
                     "must be between 1 and " + std::to_string(kMaxLandSegments),
                     std::to_string(belt.land_segments));
  }

  if (spec.pulleys.size() < 2) {
    throw InputError("pulley", "a drive needs at least 2 pulleys",
                     std::to_string(spec.pulleys.size()));
  }
  std::set<std::string> names;
  int drivers = 0;
  for (std::size_t i = 0; i < spec.pulleys.size(); ++i) {
    const PulleySpec& p = spec.pulleys[i];
    const std::string at = "pulley[" + std::to_string(i) + "]";
    if (p.name.empty()) throw InputError(at + ".name", "must not be empty", "''");
    require_printable(at + ".name", p.name);
    if (!names.insert(p.name).second) {
      throw InputError(at + ".name", "must be unique", "'" + p.name + "'");
    }
    if (p.teeth < 0) throw InputError(at + ".teeth", "must be >= 0", std::to_string(p.teeth));
    if (p.teeth > kMaxTeeth) {
      throw InputError(at + ".teeth", "must be <= " + std::to_string(kMaxTeeth),
                       std::to_string(p.teeth));
    }
    if (p.toothed()) {
      if (p.teeth < 6) {
        throw InputError(at + ".teeth", "a toothed pulley needs at least 6 teeth",
                         std::to_string(p.teeth));
      }
      if (p.diameter_m != 0.0) {
        throw InputError(at + ".diameter_m", "must be 0 for a toothed pulley (size from teeth)",
                         format_number(p.diameter_m));
      }
      require_positive(at + ".tip_land_m", p.tip_land_m);
      if (p.tip_land_m >= belt.pitch_m) {
        throw InputError(at + ".tip_land_m", "must be smaller than belt.pitch_m",
                         format_number(p.tip_land_m));
      }
    } else {
      require_positive_at_most(at + ".diameter_m", p.diameter_m, kMaxLengthM);
    }
    require_point(at + ".center_m", p.center_m, kMaxCoordinateM);
    if (p.drive_speed_rad_per_s) {
      ++drivers;
      // Zero is a static run (verification); the configuration asks for a speed > 0.
      require_non_negative_at_most(at + ".drive_speed_rad_per_s", *p.drive_speed_rad_per_s,
                                   kMaxSpeedRadPerS);
    }
    if (!std::isfinite(p.load_torque_n_m)) {
      throw InputError(at + ".load_torque_n_m", "must be finite", format_number(p.load_torque_n_m));
    }
    require_magnitude_at_most(at + ".load_torque_n_m", p.load_torque_n_m, kMaxTorqueNM);
    if (p.drive_speed_rad_per_s && p.load_torque_n_m != 0.0) {
      throw InputError(at + ".load_torque_n_m", "a speed-driven pulley takes no load torque",
                       format_number(p.load_torque_n_m));
    }
    if (p.mount == MountKind::kSlide) {
      require_positive(at + ".slide_travel_m", p.slide_travel_m);
    }
    require_non_negative_at_most(at + ".slide_travel_m", p.slide_travel_m, kMaxLengthM);
    require_point(at + ".slide_direction", p.slide_direction, kMaxDirection);
    require_point(at + ".eccentric_pivot_m", p.eccentric_pivot_m, kMaxCoordinateM);
    require_non_negative_at_most(at + ".eccentric_radius_m", p.eccentric_radius_m, kMaxLengthM);
    require_positive_at_most(at + ".inertia_kg_m2", p.inertia_kg_m2, kMaxInertiaKgM2);
    for (const char* which : {"drive_harmonics", "load_harmonics"}) {
      const auto& list =
          std::string(which) == "drive_harmonics" ? p.drive_harmonics : p.load_harmonics;
      if (list.size() > 5) {
        throw InputError(at + "." + which, "takes at most 5 harmonics",
                         std::to_string(list.size()));
      }
      for (std::size_t h = 0; h < list.size(); ++h) {
        const std::string hk = at + "." + which + "[" + std::to_string(h) + "]";
        if (list[h].order < 1) {
          throw InputError(hk + ".order", "must be >= 1", std::to_string(list[h].order));
        }
        if (list[h].order > kMaxHarmonicOrder) {
          throw InputError(hk + ".order", "must be <= " + std::to_string(kMaxHarmonicOrder),
                           std::to_string(list[h].order));
        }
        if (!std::isfinite(list[h].amplitude) || !std::isfinite(list[h].phase_rad)) {
          throw InputError(hk, "amplitude and phase must be finite");
        }
        const bool speed = std::string(which) == "drive_harmonics";
        require_magnitude_at_most(hk + (speed ? ".amplitude_rad_per_s" : ".amplitude_n_m"),
                                  list[h].amplitude, speed ? kMaxSpeedRadPerS : kMaxTorqueNM);
        require_magnitude_at_most(hk + ".phase_rad", list[h].phase_rad, kMaxPhaseRad);
      }
    }
    if (!p.drive_harmonics.empty() && !p.drive_speed_rad_per_s) {
      throw InputError(at + ".drive_harmonics", "need a speed drive");
    }
    if (p.mount == MountKind::kEccentric)
      require_positive(at + ".eccentric_radius_m", p.eccentric_radius_m);
  }
  if (drivers != 1) {
    throw InputError("pulley", "exactly one pulley must have a drive (speed)",
                     std::to_string(drivers) + " driven");
  }

  const ContactSpec& c = spec.contact;
  for (const ContactParameter& p : kContactParameters) {
    const std::string key = std::string("contact.") + p.key;
    const double value = c.*p.member;
    switch (p.rule) {
      case ContactRule::kPositiveAtMost:
        require_positive_at_most(key, value, p.max);
        break;
      case ContactRule::kNonNegativeAtMost:
        require_non_negative_at_most(key, value, p.max);
        break;
      case ContactRule::kOnTooth:
        if (!(value >= 0.0 && value <= belt.tooth_height_m)) {
          throw InputError(key, "must lie on the tooth (0 to belt.tooth_height_m)",
                           format_number(value));
        }
        break;
      case ContactRule::kQuarterTurnFromZero:
        if (!(value >= 0.0 && value < p.max)) {
          throw InputError(key, "must be in [0, pi/2)", format_number(value));
        }
        break;
      case ContactRule::kQuarterTurnAboveZero:
        if (!(value > 0.0 && value < p.max)) {
          throw InputError(key, "must be in (0, pi/2)", format_number(value));
        }
        break;
    }
  }
  const SimulationSpec& sim = spec.simulation;
  require_positive_at_most("acoustics.probe_spacing_m", spec.acoustics.probe_spacing_m,
                           kMaxLengthM);
  const auto& frequencies = spec.acoustics.analysis_frequencies_hz;
  for (std::size_t i = 0; i < frequencies.size(); ++i) {
    require_positive_at_most("acoustics.analysis_frequencies_hz[" + std::to_string(i) + "]",
                             frequencies[i], kMaxFrequencyHz);
  }
  require_non_negative_at_most("simulation.settle_revolutions", sim.settle_revolutions,
                               kMaxRevolutions);
  require_positive_at_most("simulation.record_revolutions", sim.record_revolutions,
                           kMaxRevolutions);
  require_positive_at_most("simulation.sample_rate_hz", sim.sample_rate_hz, kMaxSampleRateHz);
  if (!(sim.relative_tolerance > 0.0 && sim.relative_tolerance < 0.1)) {
    throw InputError("simulation.relative_tolerance", "must be in (0, 0.1)",
                     format_number(sim.relative_tolerance));
  }
  require_positive_at_most("simulation.absolute_tolerance_m", sim.absolute_tolerance_m,
                           kMaxAbsoluteToleranceM);
  require_positive_at_most("simulation.velocity_tolerance_m_per_s", sim.velocity_tolerance_m_per_s,
                           kMaxVelocityToleranceMPerS);
  require_positive_at_most("simulation.memory_limit_mb", sim.memory_limit_mb, kMaxMemoryLimitMb);
  require_positive_at_most("simulation.step_limit", sim.step_limit, kMaxStepLimitCount);
  if (!(sim.max_step_s > 0.0 && sim.max_step_s <= kMaxStepLimit)) {
    throw InputError("simulation.max_step_s",
                     "must be in (0, " + format_number(kMaxStepLimit) + "]",
                     format_number(sim.max_step_s));
  }
  if (!(sim.belt_offset_m >= 0.0 && sim.belt_offset_m < spec.belt.pitch_m)) {
    throw InputError("simulation.belt_offset_m",
                     "must be in [0, belt.pitch_m) (" + format_number(spec.belt.pitch_m) + ")",
                     format_number(sim.belt_offset_m));
  }
  if (sim.max_order < 1 || sim.max_order > 5) {
    throw InputError("simulation.max_order", "must be in 1..5", std::to_string(sim.max_order));
  }
  if (!(sim.jacobian_cj_change > 0.0 && sim.jacobian_cj_change < 1.0)) {
    throw InputError("simulation.jacobian_cj_change", "must be in (0, 1)",
                     format_number(sim.jacobian_cj_change));
  }
  if (!(sim.min_step_growth >= 1.0 && sim.min_step_growth <= 10.0)) {
    throw InputError("simulation.min_step_growth", "must be in [1, 10]",
                     format_number(sim.min_step_growth));
  }

  require_non_negative_at_most("preload.tension_n", spec.preload.tension_n, kMaxTensionN);
  if (!spec.preload.adjust.empty()) {
    int k = find_pulley(spec, spec.preload.adjust);
    if (k < 0) {
      throw InputError("preload.adjust", "must name a pulley", "'" + spec.preload.adjust + "'");
    }
    if (spec.pulleys[k].mount == MountKind::kFixed) {
      throw InputError("preload.adjust", "pulley '" + spec.preload.adjust +
                                             "' is on a fixed mount (give it a slide "
                                             "or an eccentric)");
    }
    require_positive("preload.tension_n", spec.preload.tension_n);
  }
  check_run_size(spec);
}

int find_pulley(const ModelSpec& spec, const std::string& name) {
  for (std::size_t i = 0; i < spec.pulleys.size(); ++i) {
    if (spec.pulleys[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int driver_index(const ModelSpec& spec) {
  for (std::size_t i = 0; i < spec.pulleys.size(); ++i) {
    if (spec.pulleys[i].drive_speed_rad_per_s) return static_cast<int>(i);
  }
  BELTCORE_DEMAND(false, "driver_index called on a spec without a driven pulley");
}

ModelSpec spec_from_json(const json& root) {
  ModelSpec spec;
  ObjectReader top(root, "");

  ObjectReader belt(top.at("belt"), "belt");
  spec.belt.teeth = belt.integer("teeth", 3, kMaxTeeth);
  spec.belt.pitch_m = belt.number("pitch_m");
  spec.belt.width_m = belt.number("width_m");
  spec.belt.tooth_height_m = belt.number("tooth_height_m");
  spec.belt.tooth_width_m = belt.number("tooth_width_m");
  spec.belt.profile = parse_enum("belt.profile", belt.text("profile"), kProfiles);
  spec.belt.mass_per_length_kg_per_m = belt.number("mass_per_length_kg_per_m");
  spec.belt.cord_stiffness_n = belt.number("cord_stiffness_n");
  spec.belt.pitch_line_to_back_m = belt.number("pitch_line_to_back_m");
  spec.belt.pitch_line_differential_m = belt.number("pitch_line_differential_m");
  spec.belt.bending_stiffness_n_m_per_rad = belt.number("bending_stiffness_n_m_per_rad");
  spec.belt.bending_damping_n_m_s_per_rad = belt.number("bending_damping_n_m_s_per_rad");
  spec.belt.cord_damping_n_s_per_m = belt.number("cord_damping_n_s_per_m");
  spec.belt.fulcrum_offset_m = belt.number("fulcrum_offset_m");
  if (belt.has("model")) {
    spec.belt.model = parse_enum("belt.model", belt.text("model"), kBeltModels);
  }
  if (belt.has("land_segments")) {
    spec.belt.land_segments =
        belt.integer("land_segments", 1, kMaxLandSegments,
                     "must be between 1 and " + std::to_string(kMaxLandSegments));
  }
  if (belt.has("measuring_tension_n")) {
    spec.belt.measuring_tension_n = belt.number("measuring_tension_n");
  }
  if (belt.has("bending_loss_factor")) {
    spec.belt.bending_loss_factor = belt.number("bending_loss_factor");
  }
  belt.finish();

  const json& pulleys = top.at("pulley");
  if (!pulleys.is_array()) throw InputError("pulley", "must be an array", pulleys.dump());
  for (std::size_t i = 0; i < pulleys.size(); ++i) {
    ObjectReader r(pulleys[i], "pulley[" + std::to_string(i) + "]");
    PulleySpec p;
    p.name = r.text("name");
    p.teeth = r.integer("teeth", 0, kMaxTeeth);
    p.diameter_m = r.number("diameter_m");
    p.side = parse_enum(r.key_path("side"), r.text("side"), kSides);
    p.center_m = r.vec2("center_m");
    p.drive_speed_rad_per_s = r.optional_number("drive_speed_rad_per_s");
    p.load_torque_n_m = r.number("load_torque_n_m");
    p.drive_harmonics =
        harmonics(r.at("drive_harmonics"), r.key_path("drive_harmonics"), "amplitude_rad_per_s");
    p.load_harmonics =
        harmonics(r.at("load_harmonics"), r.key_path("load_harmonics"), "amplitude_n_m");
    p.inertia_kg_m2 = r.number("inertia_kg_m2");
    p.tip_land_m = r.number("tip_land_m");
    p.mount = parse_enum(r.key_path("mount"), r.text("mount"), kMounts);
    p.slide_direction = r.vec2("slide_direction");
    p.slide_travel_m = r.number("slide_travel_m");
    p.eccentric_pivot_m = r.vec2("eccentric_pivot_m");
    p.eccentric_radius_m = r.number("eccentric_radius_m");
    r.finish();
    spec.pulleys.push_back(p);
  }

  ObjectReader contact(top.at("contact"), "contact");
  ContactSpec& c = spec.contact;
  for (const ContactParameter& p : kContactParameters) c.*p.member = contact.number(p.key);
  contact.finish();

  ObjectReader simulation(top.at("simulation"), "simulation");
  SimulationSpec& sim = spec.simulation;
  sim.settle_revolutions = simulation.number("settle_revolutions");
  sim.record_revolutions = simulation.number("record_revolutions");
  sim.sample_rate_hz = simulation.number("sample_rate_hz");
  sim.relative_tolerance = simulation.number("relative_tolerance");
  sim.absolute_tolerance_m = simulation.number("absolute_tolerance_m");
  sim.velocity_tolerance_m_per_s = simulation.number("velocity_tolerance_m_per_s");
  sim.max_order = simulation.integer("max_order", 1, 5, "must be in 1..5");
  sim.max_step_s = simulation.number("max_step_s");
  sim.jacobian_cj_change = simulation.number("jacobian_cj_change");
  sim.min_step_growth = simulation.number("min_step_growth");
  if (simulation.has("memory_limit_mb")) sim.memory_limit_mb = simulation.number("memory_limit_mb");
  if (simulation.has("step_limit")) sim.step_limit = simulation.number("step_limit");
  if (simulation.has("belt_offset_m")) sim.belt_offset_m = simulation.number("belt_offset_m");
  simulation.finish();

  ObjectReader acoustics(top.at("acoustics"), "acoustics");
  spec.acoustics.probe_spacing_m = acoustics.number("probe_spacing_m");
  spec.acoustics.analysis_frequencies_hz = acoustics.numbers("analysis_frequencies_hz");
  acoustics.finish();

  ObjectReader preload(top.at("preload"), "preload");
  spec.preload.tension_n = preload.number("tension_n");
  spec.preload.adjust = preload.text("adjust");
  preload.finish();
  top.finish();

  validate(spec);
  return spec;
}

json parse_spec_json(const std::string& text) {
  try {
    return json::parse(mark_non_finite(text));
  } catch (const json::exception& e) {  // a syntax error, or an integer past a double's range
    throw InputError("", std::string("model spec is not valid JSON: ") + e.what());
  }
}

ModelSpec spec_from_json_text(const std::string& text) {
  return spec_from_json(parse_spec_json(text));
}

json spec_to_json(const ModelSpec& spec) {
  json belt = {{"teeth", spec.belt.teeth},
               {"pitch_m", spec.belt.pitch_m},
               {"width_m", spec.belt.width_m},
               {"tooth_height_m", spec.belt.tooth_height_m},
               {"tooth_width_m", spec.belt.tooth_width_m},
               {"profile", enum_name(spec.belt.profile, kProfiles)},
               {"mass_per_length_kg_per_m", spec.belt.mass_per_length_kg_per_m},
               {"cord_stiffness_n", spec.belt.cord_stiffness_n},
               {"pitch_line_to_back_m", spec.belt.pitch_line_to_back_m},
               {"pitch_line_differential_m", spec.belt.pitch_line_differential_m},
               {"bending_stiffness_n_m_per_rad", spec.belt.bending_stiffness_n_m_per_rad},
               {"bending_damping_n_m_s_per_rad", spec.belt.bending_damping_n_m_s_per_rad},
               {"cord_damping_n_s_per_m", spec.belt.cord_damping_n_s_per_m},
               {"fulcrum_offset_m", spec.belt.fulcrum_offset_m},
               {"model", enum_name(spec.belt.model, kBeltModels)},
               {"land_segments", spec.belt.land_segments}};
  // Written only when set, as the Python side does: a spec of before stays the same text.
  if (spec.belt.measuring_tension_n != 0.0) {
    belt["measuring_tension_n"] = spec.belt.measuring_tension_n;
  }
  if (spec.belt.bending_loss_factor != 0.0) {
    belt["bending_loss_factor"] = spec.belt.bending_loss_factor;
  }
  json pulleys = json::array();
  for (const PulleySpec& p : spec.pulleys) {
    pulleys.push_back(
        {{"name", p.name},
         {"teeth", p.teeth},
         {"diameter_m", p.diameter_m},
         {"side", enum_name(p.side, kSides)},
         {"center_m", vec2_json(p.center_m)},
         {"drive_speed_rad_per_s",
          p.drive_speed_rad_per_s ? json(*p.drive_speed_rad_per_s) : json(nullptr)},
         {"load_torque_n_m", p.load_torque_n_m},
         {"drive_harmonics", harmonics_json(p.drive_harmonics, "amplitude_rad_per_s")},
         {"load_harmonics", harmonics_json(p.load_harmonics, "amplitude_n_m")},
         {"inertia_kg_m2", p.inertia_kg_m2},
         {"tip_land_m", p.tip_land_m},
         {"mount", enum_name(p.mount, kMounts)},
         {"slide_direction", vec2_json(p.slide_direction)},
         {"slide_travel_m", p.slide_travel_m},
         {"eccentric_pivot_m", vec2_json(p.eccentric_pivot_m)},
         {"eccentric_radius_m", p.eccentric_radius_m}});
  }
  const ContactSpec& c = spec.contact;
  const SimulationSpec& sim = spec.simulation;
  json contact = json::object();
  for (const ContactParameter& p : kContactParameters) contact[p.key] = c.*p.member;
  json simulation = {{"settle_revolutions", sim.settle_revolutions},
                     {"record_revolutions", sim.record_revolutions},
                     {"sample_rate_hz", sim.sample_rate_hz},
                     {"relative_tolerance", sim.relative_tolerance},
                     {"absolute_tolerance_m", sim.absolute_tolerance_m},
                     {"velocity_tolerance_m_per_s", sim.velocity_tolerance_m_per_s},
                     {"max_order", sim.max_order},
                     {"max_step_s", sim.max_step_s},
                     {"jacobian_cj_change", sim.jacobian_cj_change},
                     {"min_step_growth", sim.min_step_growth},
                     {"memory_limit_mb", sim.memory_limit_mb},
                     {"step_limit", sim.step_limit},
                     {"belt_offset_m", sim.belt_offset_m}};
  return {{"belt", belt},
          {"pulley", pulleys},
          {"contact", contact},
          {"simulation", simulation},
          {"acoustics",
           {{"probe_spacing_m", spec.acoustics.probe_spacing_m},
            {"analysis_frequencies_hz", spec.acoustics.analysis_frequencies_hz}}},
          {"preload", {{"tension_n", spec.preload.tension_n}, {"adjust", spec.preload.adjust}}}};
}

}  // namespace beltcore
