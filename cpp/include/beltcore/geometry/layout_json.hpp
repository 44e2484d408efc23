#pragma once
/// The layout report as JSON, in the units a designer reads (mm, deg, Hz, N, r/min):
/// the one definition of the report's keys, shared by `beltcore check --json` and
/// `beltcore-sim`. Each key names its unit.

#include <nlohmann/json.hpp>

#include "beltcore/geometry/layout.hpp"

namespace beltcore {

/// Converts a report to JSON. `spec` is the spec it was computed from (for names).
nlohmann::json layout_report_to_json(const ModelSpec& spec, const LayoutReport& report);

}  // namespace beltcore
