// The pipeline (run()): the stages in order give what the stages called one by one give,
// sample for sample, a stop requested through its hooks ends the time march, and the
// assembled hook sees, before the march, the spans' static lines the record ends with.
#include <gtest/gtest.h>

#include "beltcore/pipeline/run.hpp"
#include "test_specs.hpp"

namespace beltcore {
namespace {

// A 100-tooth belt on 22/48 pulleys at 600 r/min, set to 300 N; a short record.
ModelSpec short_drive() {
  ModelSpec spec = testing::crank_cam(testing::paper_belt(100), 600.0);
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

TEST(Pipeline, AssembledHookSeesTheStaticLinesBeforeTheMarch) {
  RunHooks hooks;
  std::vector<SpanProbes> lines;
  double tension = 0.0, reached_at_hook = -1.0, reached = 0.0;
  hooks.progress = [&](double t, double) { reached = t; };
  hooks.assembled = [&](const BeltModel& model, const std::vector<SpanProbes>& l) {
    lines = l;
    tension = model.static_tension_n;
    reached_at_hook = reached;
  };
  const RunResult r = run(short_drive(), hooks);
  EXPECT_EQ(reached_at_hook, 0.0);  // no time marched yet
  EXPECT_EQ(tension, r.model->static_tension_n);
  ASSERT_EQ(lines.size(), r.spans.size());
  for (std::size_t k = 0; k < lines.size(); ++k) {
    EXPECT_EQ(lines[k].from, r.spans[k].from);
    EXPECT_EQ(lines[k].to, r.spans[k].to);
    EXPECT_EQ(lines[k].start_m, r.spans[k].start_m);
    EXPECT_EQ(lines[k].end_m, r.spans[k].end_m);
    EXPECT_EQ(lines[k].normal, r.spans[k].normal);
    EXPECT_EQ(lines[k].length_m, r.spans[k].length_m);
    EXPECT_TRUE(lines[k].displacement_m.empty());
  }
}

}  // namespace
}  // namespace beltcore
