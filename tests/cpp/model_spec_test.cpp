// Model spec: JSON round trip and invariant checks with exact messages.
#include "beltcore/spec/model_spec.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <nlohmann/json.hpp>

#include "beltcore/common/error.hpp"
#include "test_specs.hpp"

namespace beltcore {
namespace {

ModelSpec two_pulley() {
  ModelSpec spec;
  spec.belt = testing::paper_belt(100);
  spec.pulleys = {testing::toothed("crank", 22, 0.0, 0.0), testing::toothed("cam", 48, 0.0, 0.3)};
  spec.pulleys[0].drive_speed_rad_per_s = 200.0;
  spec.pulleys[1].load_torque_n_m = 5.0;
  spec.preload.tension_n = 150.0;
  spec.contact = testing::default_contact();
  spec.simulation = testing::default_simulation();
  return spec;
}

// The InputError message of reading a spec from its JSON text, or "no error".
std::string message_of_text(const std::string& text) {
  try {
    spec_from_json_text(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string message_of(const nlohmann::json& j) { return message_of_text(j.dump()); }

TEST(ModelSpec, JsonRoundTripIsExact) {
  const ModelSpec spec = two_pulley();
  const nlohmann::json j = spec_to_json(spec);
  EXPECT_EQ(spec_to_json(spec_from_json(j)), j);
  EXPECT_EQ(j["pulley"][1]["drive_speed_rad_per_s"], nullptr);
}

TEST(ModelSpec, RejectsUnknownAndMissingKeys) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["belt"]["pich_m"] = 0.01;
  EXPECT_EQ(message_of(j), "belt.pich_m: unknown key");
  j = spec_to_json(two_pulley());
  j["pulley"][1].erase("tip_land_m");
  EXPECT_EQ(message_of(j), "pulley[1].tip_land_m: is required");
  j = spec_to_json(two_pulley());
  j["pulley"][0]["side"] = "front";
  EXPECT_EQ(message_of(j), "pulley[0].side: must be one of 'teeth', 'back' (got 'front')");
}

TEST(ModelSpec, BeltModelKeys) {
  nlohmann::json j = spec_to_json(two_pulley());
  EXPECT_EQ(j["belt"]["model"], "paper");
  j["belt"]["model"] = "beam";
  EXPECT_EQ(message_of(j), "belt.model: must be one of 'paper', 'land' (got 'beam')");
  j = spec_to_json(two_pulley());
  j["belt"]["land_segments"] = 0;
  EXPECT_EQ(message_of(j), "belt.land_segments: must be between 1 and 32 (got 0)");
  // Both keys are optional: a spec written before them reads as the paper's model.
  j = spec_to_json(two_pulley());
  j["belt"].erase("model");
  j["belt"].erase("land_segments");
  EXPECT_EQ(spec_from_json(j).belt.model, BeltModelKind::kPaper);
  EXPECT_EQ(spec_from_json(j).belt.land_segments, 8);
}

TEST(ModelSpec, InvariantMessages) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["belt"]["teeth"] = -3;
  EXPECT_EQ(message_of(j), "belt.teeth: must be >= 3 (got -3)");
  j = spec_to_json(two_pulley());
  j["pulley"][1]["drive_speed_rad_per_s"] = 10.0;
  j["pulley"][1]["load_torque_n_m"] = 0.0;
  EXPECT_EQ(message_of(j), "pulley: exactly one pulley must have a drive (speed) (got 2 driven)");
  j = spec_to_json(two_pulley());
  j["simulation"]["max_step_s"] = 1e-4;  // longer than the watched roots' refresh interval
  EXPECT_EQ(message_of(j), "simulation.max_step_s: must be in (0, 5e-05] (got 0.0001)");
  j = spec_to_json(two_pulley());
  j["simulation"]["belt_offset_m"] = j["belt"]["pitch_m"];  // one pitch: offset 0's belt
  EXPECT_EQ(message_of(j),
            "simulation.belt_offset_m: must be in [0, belt.pitch_m) (0.009525) (got 0.009525)");
  j["simulation"]["belt_offset_m"] = -1e-3;
  EXPECT_EQ(message_of(j),
            "simulation.belt_offset_m: must be in [0, belt.pitch_m) (0.009525) (got -0.001)");
  j["simulation"].erase("belt_offset_m");  // optional: a spec written before it starts at 0
  EXPECT_EQ(spec_from_json(j).simulation.belt_offset_m, 0.0);
  j = spec_to_json(two_pulley());
  j["simulation"]["jacobian_cj_change"] = 1.0;
  EXPECT_EQ(message_of(j), "simulation.jacobian_cj_change: must be in (0, 1) (got 1)");
  j = spec_to_json(two_pulley());
  j["simulation"]["min_step_growth"] = 0.9;
  EXPECT_EQ(message_of(j), "simulation.min_step_growth: must be in [1, 10] (got 0.9)");
  j = spec_to_json(two_pulley());
  j["pulley"][1]["name"] = "crank";
  EXPECT_EQ(message_of(j), "pulley[1].name: must be unique (got 'crank')");
  j = spec_to_json(two_pulley());
  j["preload"]["adjust"] = "cam";
  EXPECT_EQ(message_of(j),
            "preload.adjust: pulley 'cam' is on a fixed mount (give it a slide or an eccentric)");
  EXPECT_THROW(spec_from_json_text("{not json"), InputError);
}

// The spec's text with the number 12345.678 at `key` replaced by `token`.
std::string with_token(nlohmann::json j, const nlohmann::json::json_pointer& key,
                       const std::string& token) {
  j[key] = 12345.678;
  std::string text = j.dump();
  return text.replace(text.find("12345.678"), 9, token);
}

TEST(ModelSpec, IntegersAreReadAs64BitAndRangeChecked) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["belt"]["teeth"] = 4294967412;  // 116 in 32 bits
  EXPECT_EQ(message_of(j), "belt.teeth: must be <= 10000 (got 4294967412)");
  j["belt"]["teeth"] = std::int64_t{-1099511627776};
  EXPECT_EQ(message_of(j), "belt.teeth: must be >= 3 (got -1099511627776)");
  j = spec_to_json(two_pulley());
  j["pulley"][0]["teeth"] = std::uint64_t{18446744073709551615u};
  EXPECT_EQ(message_of(j), "pulley[0].teeth: must be <= 10000 (got 18446744073709551615)");
  j["pulley"][0]["teeth"] = 1000000000000;
  EXPECT_EQ(message_of(j), "pulley[0].teeth: must be <= 10000 (got 1000000000000)");
  j = spec_to_json(two_pulley());
  j["pulley"][0]["drive_harmonics"] = {
      {{"order", 4294967298}, {"amplitude_rad_per_s", 1.0}, {"phase_rad", 0.0}}};
  EXPECT_EQ(message_of(j), "pulley[0].drive_harmonics[0].order: must be <= 1000 (got 4294967298)");
  j = spec_to_json(two_pulley());
  j["simulation"]["max_order"] = 4294967298;
  EXPECT_EQ(message_of(j), "simulation.max_order: must be in 1..5 (got 4294967298)");
}

TEST(ModelSpec, NonFiniteNumbersNameTheirKey) {
  const nlohmann::json j = spec_to_json(two_pulley());
  using P = nlohmann::json::json_pointer;
  EXPECT_EQ(message_of_text(with_token(j, P("/belt/pitch_m"), "Infinity")),
            "belt.pitch_m: must be finite (got Infinity)");
  EXPECT_EQ(message_of_text(with_token(j, P("/belt/pitch_m"), "1e400")),
            "belt.pitch_m: must be finite (got 1e400)");
  EXPECT_EQ(message_of_text(with_token(j, P("/belt/pitch_m"), "1" + std::string(400, '0'))),
            "belt.pitch_m: must be finite (got 1" + std::string(400, '0') + ")");
  EXPECT_EQ(message_of_text(with_token(j, P("/pulley/1/load_torque_n_m"), "NaN")),
            "pulley[1].load_torque_n_m: must be finite (got NaN)");
  EXPECT_EQ(message_of_text(with_token(j, P("/preload/tension_n"), "-Infinity")),
            "preload.tension_n: must be finite (got -Infinity)");
  EXPECT_EQ(message_of_text(with_token(j, P("/pulley/0/center_m/0"), "NaN")),
            "pulley[0].center_m: must be an array of two finite numbers [x, y] (got [NaN,0.0])");
  // The same words inside a string are left alone.
  nlohmann::json named = j;
  named["pulley"][1]["name"] = "NaN Infinity";
  EXPECT_EQ(message_of_text(named.dump()), "no error");
}

// The measuring tension takes at most 1 % of cord strain; an older spec without it is
// the paper's belt, whose pitch is its unstretched one.
TEST(ModelSpec, MeasuringTensionIsAStrainOfAtMostOnePercent) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["belt"]["cord_stiffness_n"] = 4e5;
  j["belt"]["measuring_tension_n"] = 4001.0;
  EXPECT_EQ(message_of(j),
            "belt.measuring_tension_n: must be in [0, 4000] (at most 1 % of cord strain: "
            "belt.cord_stiffness_n / 100) (got 4001)");
  j["belt"]["measuring_tension_n"] = -1.0;
  EXPECT_EQ(message_of(j).rfind("belt.measuring_tension_n: must be in [0, 4000]", 0), 0u);
  j["belt"].erase("measuring_tension_n");
  EXPECT_EQ(spec_from_json(j).belt.measuring_tension_n, 0.0);
  j["belt"]["measuring_tension_n"] = 400.0;
  const BeltSpec belt = spec_from_json(j).belt;
  EXPECT_DOUBLE_EQ(free_pitch_m(belt), belt.pitch_m / 1.001);
}

// A bending loss factor is a tan delta in [0, 2] and replaces the bending damping, which
// must then be 0; a spec without it keeps the damping as given.
TEST(ModelSpec, BendingLossFactorReplacesTheBendingDamping) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["belt"]["bending_damping_n_m_s_per_rad"] = 2e-3;
  j["belt"]["bending_loss_factor"] = 0.1;
  EXPECT_EQ(message_of(j),
            "belt.bending_loss_factor: replaces belt.bending_damping_n_m_s_per_rad, which must "
            "then be 0 (is 0.002) (got 0.1)");
  j["belt"]["bending_damping_n_m_s_per_rad"] = 0.0;
  j["belt"]["bending_loss_factor"] = 2.5;
  EXPECT_EQ(message_of(j), "belt.bending_loss_factor: must be in [0, 2] (tan delta) (got 2.5)");
  j["belt"]["bending_loss_factor"] = 0.1;
  EXPECT_EQ(message_of(j), "no error");
  EXPECT_EQ(spec_to_json(spec_from_json(j))["belt"]["bending_loss_factor"], 0.1);
  j["belt"].erase("bending_loss_factor");
  EXPECT_FALSE(spec_to_json(spec_from_json(j))["belt"].contains("bending_loss_factor"));
}

TEST(ModelSpec, NamesWithoutControlCharacters) {
  nlohmann::json j = spec_to_json(two_pulley());
  j["pulley"][0]["name"] = std::string("cr\0ank", 6);
  EXPECT_EQ(message_of(j),
            "pulley[0].name: must not contain control characters (got 'cr\\x00ank')");
}

// Every decimal of the spec has a range: 1e300 and -1e300 at any number of the JSON form
// (harmonics and an analysis frequency included) are refused naming that number's key.
TEST(ModelSpec, EveryDecimalIsRangeChecked) {
  ModelSpec spec = two_pulley();
  spec.pulleys[0].drive_harmonics = {{2, 1.0, 0.5}};
  spec.pulleys[1].load_harmonics = {{2, 1.0, 0.5}};
  spec.acoustics.analysis_frequencies_hz = {100.0};
  spec.belt.measuring_tension_n = 100.0;  // written only when set
  spec.belt.bending_damping_n_m_s_per_rad = 0.0;
  spec.belt.bending_loss_factor = 0.1;  // written only when set
  const nlohmann::json j = spec_to_json(spec);
  ASSERT_EQ(message_of(j), "no error");
  int decimals = 0;
  const nlohmann::json flat = j.flatten();
  for (const auto& [pointer, value] : flat.items()) {
    if (!value.is_number_float()) continue;
    // The key as messages name it: /pulley/1/center_m/0 -> pulley[1].center_m.
    const nlohmann::json::json_pointer p(pointer);
    std::vector<std::string> parts;
    for (auto q = p; !q.empty(); q = q.parent_pointer()) parts.insert(parts.begin(), q.back());
    std::string key;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!std::isdigit(static_cast<unsigned char>(parts[i][0]))) {
        key += (key.empty() ? "" : ".") + parts[i];
      } else if (parts[i - 1] != "center_m" && parts[i - 1] != "slide_direction" &&
                 parts[i - 1] != "eccentric_pivot_m") {
        key += "[" + parts[i] + "]";
      }
    }
    for (const double huge : {1e300, -1e300}) {
      nlohmann::json edited = j;
      edited[p] = huge;
      const std::string message = message_of(edited);
      EXPECT_EQ(message.rfind(key + ": ", 0), 0u) << pointer << " = " << huge << ": " << message;
    }
    ++decimals;
  }
  EXPECT_EQ(decimals, 72);
  using P = nlohmann::json::json_pointer;
  nlohmann::json edited = j;
  edited[P("/pulley/1/load_torque_n_m")] = 1e300;
  EXPECT_EQ(message_of(edited),
            "pulley[1].load_torque_n_m: must be in [-1e+06, 1e+06] (got 1e+300)");
  edited = j;
  edited[P("/belt/pitch_m")] = 0.2;
  EXPECT_EQ(message_of(edited), "belt.pitch_m: must be <= 0.1 (got 0.2)");
  edited = j;
  edited[P("/pulley/0/center_m/1")] = -1e3;
  EXPECT_EQ(message_of(edited),
            "pulley[0].center_m: coordinates must be in [-100, 100] (got [0, -1000])");
}

// The run's size before it starts: samples x (teeth x 101 + probes x 16 + ...) bytes, and
// the fewest integration steps; refused above the spec's limits with the estimate.
TEST(ModelSpec, RunSizeIsEstimatedAndLimited) {
  ModelSpec spec = two_pulley();  // 100 teeth at 200 rad/s: a revolution is pi/100 s
  RunSize size = estimate_run_size(spec);
  EXPECT_EQ(size.samples, 1257.0);  // floor(2 pi / 100 x 20000) + 1
  EXPECT_EQ(size.probes, 239.0);    // ceil(100 x 9.525 mm / 4 mm)
  const double per_sample = 16.0 + 100.0 * 101.0 + 2.0 * 40.0 + 239.0 * 16.0;
  EXPECT_NEAR(size.memory_mb, 1257.0 * per_sample * 1e-6, 1e-12);
  EXPECT_NEAR(size.simulated_s, 4.0 * M_PI / 100.0, 1e-15);
  EXPECT_NEAR(size.expected_steps, 4.0 * M_PI / 100.0 / 50e-6, 1e-9);
  spec.belt.model = BeltModelKind::kLand;  // 3 links per pitch, 6 state each
  spec.belt.land_segments = 2;
  EXPECT_NEAR(estimate_run_size(spec).memory_mb, 1257.0 * (per_sample + 100.0 * 3.0 * 48.0) * 1e-6,
              1e-12);

  nlohmann::json j = spec_to_json(two_pulley());
  j["simulation"]["sample_rate_hz"] = 1e7;
  j["simulation"]["record_revolutions"] = 10.0;
  EXPECT_EQ(message_of(j),
            "simulation.memory_limit_mb: the recorded results would take about 44045.1 MB "
            "(3.14159e+06 samples x 100 teeth, 239 probes); lower "
            "simulation.record_revolutions or simulation.sample_rate_hz, or raise this limit "
            "(got 4096)");
  j["simulation"]["memory_limit_mb"] = 5e4;
  EXPECT_EQ(message_of(j), "no error");
  j = spec_to_json(two_pulley());
  j["simulation"]["settle_revolutions"] = 2000.0;
  EXPECT_EQ(message_of(j),
            "simulation.step_limit: the run would take at least 1.25789e+06 integration steps "
            "(62.8947 s simulated at steps of at most 5e-05 s); lower "
            "simulation.settle_revolutions or simulation.record_revolutions, or raise this "
            "limit (got 1e+06)");
  j["simulation"]["step_limit"] = 2e6;
  EXPECT_EQ(message_of(j), "no error");
  // A spec without the optional limits takes the defaults.
  j = spec_to_json(two_pulley());
  j["simulation"].erase("memory_limit_mb");
  j["simulation"].erase("step_limit");
  EXPECT_EQ(spec_from_json(j).simulation.memory_limit_mb, kDefaultMemoryLimitMb);
  EXPECT_EQ(spec_from_json(j).simulation.step_limit, kDefaultStepLimit);
}

// Arrays nested 100,000 deep overflowed the stack; deeper than 64 is refused unparsed.
TEST(ModelSpec, DeepNestingIsRefused) {
  const auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_EQ(message_of_text(nested(100000)),
            "model spec nests arrays and objects deeper than 64 levels (a spec has 4)");
  EXPECT_EQ(message_of_text(nested(65)),
            "model spec nests arrays and objects deeper than 64 levels (a spec has 4)");
  EXPECT_EQ(message_of_text(nested(2)), "must be a JSON object (got [[]])");
  // Brackets inside strings do not count.
  nlohmann::json j = spec_to_json(two_pulley());
  j["pulley"][1]["name"] = std::string(100, '[');
  EXPECT_EQ(message_of(j), "no error");
}

}  // namespace
}  // namespace beltcore
