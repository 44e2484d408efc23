#pragma once
/// The pipeline: a model spec through every stage of a simulation, in order, one call.
/// The bindings and beltcore-sim call run() and only convert its result; the stages it
/// calls stay public for verification runs that need one of them alone.
///
///   layout and assembly (assemble(): the layout stage, the model, its static stage)
///   -> the record's sampling checked against the analysis frequencies (check_sampling)
///   -> the time march (simulate(): IDA with contact events, sampled on a uniform grid)
///   -> the Lagrangian-to-Eulerian span sampling (sample_spans)
///
/// Spectra, the boundary element sound power and the report follow in Python.

#include <functional>
#include <memory>
#include <vector>

#include "beltcore/march/simulate.hpp"
#include "beltcore/model/belt_model.hpp"
#include "beltcore/sampling/span_probes.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace beltcore {

/// What a caller may watch and stop during a run.
struct RunHooks {
  /// Simulated time reached and the end time, s (called from the time march).
  Progress progress;
  /// Polled during the time march; true stops it with an IntegrationError.
  std::function<bool(double t)> interrupted;
  /// Called once the model is assembled (its static state found) and before the time
  /// march, with the spans' static lines (span_lines(): no samples yet). The sound stage
  /// needs only these and the static tension for its mesh and its boundary element
  /// matrices, so a caller may prepare them while the march runs.
  std::function<void(const BeltModel& model, const std::vector<SpanProbes>& lines)> assembled;
};

/// A run's results: the assembled model (its layout, static stage and placement), the
/// time march's record and the spans' probes.
struct RunResult {
  std::unique_ptr<BeltModel> model;
  SimulationResult result;
  std::vector<SpanProbes> spans;
};

/// Runs `spec` (validated: spec_from_json) through the stages above. Throws InputError for
/// an infeasible layout or a record that cannot resolve an analysis frequency (before any
/// integration), IntegrationError if the time march fails or is stopped.
RunResult run(const ModelSpec& spec, const RunHooks& hooks = {});

}  // namespace beltcore
