#pragma once
/// The HDF5 results file, written by beltcore-sim and read (and written) by the Python
/// package with the same layout (python/beltcore/simulation.py documents it).

#include <string>
#include <vector>

#include "beltcore/sampling/span_probes.hpp"

namespace beltcore {

/// Writes `result` and the span probes to `path` through a temporary file renamed at the
/// end (no partial file on failure). `spec_json` and `config_toml` are stored as
/// attributes; pulley_names name the spans' ends. Throws std::runtime_error if HDF5 fails.
void write_results_h5(const std::string& path, const SimulationResult& result,
                      const std::vector<SpanProbes>& spans,
                      const std::vector<double>& analysis_frequencies_hz,
                      const std::vector<std::string>& pulley_names, const std::string& spec_json,
                      const std::string& config_toml, double static_tension_n);

}  // namespace beltcore
