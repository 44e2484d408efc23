// Model spec: JSON round trip and invariant checks with exact messages.
#include "beltcore/spec/model_spec.hpp"

#include <gtest/gtest.h>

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

std::string message_of(const nlohmann::json& j) {
  try {
    spec_from_json(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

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
  EXPECT_EQ(message_of(j), "belt.land_segments: must be between 1 and 16 (got 0)");
  // Both keys are optional: a spec written before them reads as the paper's model.
  j = spec_to_json(two_pulley());
  j["belt"].erase("model");
  j["belt"].erase("land_segments");
  EXPECT_EQ(spec_from_json(j).belt.model, BeltModelKind::kPaper);
  EXPECT_EQ(spec_from_json(j).belt.land_segments, 2);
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

}  // namespace
}  // namespace beltcore
