#pragma once
/// The HDF5 results file, written by beltcore-sim and read (and written) by the Python
/// package with the same layout (python/beltcore/simulation.py documents it).

#include <string>

#include "beltcore/pipeline/simulate.hpp"

namespace beltcore {

/// Writes `result` to `path` through a temporary file renamed at the end (no partial
/// file on failure). `spec_json` and `config_toml` are stored as attributes.
/// Throws std::runtime_error if HDF5 fails.
void write_results_h5(const std::string& path, const SimulationResult& result,
                      const std::string& spec_json, const std::string& config_toml,
                      double static_tension_n);

}  // namespace beltcore
