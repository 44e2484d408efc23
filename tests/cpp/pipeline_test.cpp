// The pipeline (run()): the stages in order give what the stages called one by one give,
// sample for sample, and a stop requested through its hooks ends the time march.
#include <gtest/gtest.h>

#include "beltcore/pipeline/run.hpp"
#include "test_specs.hpp"

namespace beltcore {
namespace {

// A 100-tooth belt on a 22-tooth crank at 600 r/min and a 48-tooth cam 310 mm above it,
// set to 300 N by its slide; a short record.
ModelSpec short_drive() {
  ModelSpec spec;
  spec.belt = testing::paper_belt(100);
  spec.pulleys = {testing::toothed("crank", 22, 0.0, 0.0), testing::toothed("cam", 48, 0.0, 0.31)};
  spec.pulleys[0].drive_speed_rad_per_s = 600.0 * M_PI / 30.0;
  spec.pulleys[1].mount = MountKind::kSlide;
  spec.pulleys[1].slide_direction = {0.0, 1.0};
  spec.pulleys[1].slide_travel_m = 0.05;
  spec.preload = {300.0, "cam"};
  spec.contact = testing::default_contact();
  spec.simulation = testing::default_simulation();
  spec.simulation.settle_revolutions = 0.05;
  spec.simulation.record_revolutions = 0.1;
  spec.acoustics.analysis_frequencies_hz = {220.0};
  return spec;
}

TEST(Pipeline, RunGivesWhatTheStagesGiveOneByOne) {
  const ModelSpec spec = short_drive();
  const RunResult r = run(spec);
  auto model = assemble(spec);
  check_sampling(*model);
  const SimulationResult result = simulate(*model);
  const std::vector<SpanProbes> spans = sample_spans(*model, result);
  EXPECT_EQ(r.model->static_tension_n, model->static_tension_n);
  EXPECT_EQ(r.result.time_s, result.time_s);
  EXPECT_EQ(r.result.tooth_state, result.tooth_state);
  EXPECT_EQ(r.result.contact_force_n, result.contact_force_n);
  EXPECT_EQ(r.result.stats.steps, result.stats.steps);
  ASSERT_EQ(r.spans.size(), spans.size());
  for (std::size_t k = 0; k < spans.size(); ++k) {
    EXPECT_EQ(r.spans[k].displacement_m, spans[k].displacement_m);
    EXPECT_EQ(r.spans[k].velocity_amplitude_m_per_s, spans[k].velocity_amplitude_m_per_s);
  }
}

TEST(Pipeline, HooksStopTheTimeMarch) {
  double reached = 0.0;
  RunHooks hooks;
  hooks.progress = [&](double t, double) { reached = t; };
  hooks.interrupted = [](double t) { return t > 1e-3; };
  EXPECT_THROW(run(short_drive(), hooks), IntegrationError);
  EXPECT_GT(reached, 0.0);
  EXPECT_LT(reached, 0.02);
}

}  // namespace
}  // namespace beltcore
