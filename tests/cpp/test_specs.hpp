#pragma once
// Small specs built in code for the C++ tests (SI).
#include "beltcore/spec/model_spec.hpp"

namespace beltcore::testing {

inline BeltSpec paper_belt(int teeth) {
  BeltSpec b;
  b.teeth = teeth;
  b.pitch_m = 9.525e-3;
  b.width_m = 25e-3;
  b.tooth_height_m = 3.5e-3;
  b.tooth_width_m = 3.0e-3;
  b.mass_per_length_kg_per_m = 0.12;
  b.cord_stiffness_n = 4e5;
  b.pitch_line_to_back_m = 1.3e-3;
  b.pitch_line_differential_m = 0.686e-3;
  return b;
}

inline PulleySpec toothed(const std::string& name, int teeth, double x, double y) {
  PulleySpec p;
  p.name = name;
  p.teeth = teeth;
  p.center_m = {x, y};
  p.tip_land_m = 6.525e-3;
  return p;
}

inline PulleySpec plain_back(const std::string& name, double diameter, double x, double y) {
  PulleySpec p;
  p.name = name;
  p.diameter_m = diameter;
  p.side = PulleySide::kBack;
  p.center_m = {x, y};
  return p;
}

}  // namespace beltcore::testing
