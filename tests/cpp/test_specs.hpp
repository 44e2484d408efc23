#pragma once
// Small specs built in code for the C++ tests (SI).
#include <cmath>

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
  b.bending_stiffness_n_m_per_rad = 17.3e-3 * 180.0 / M_PI;  // paper Table 6: 17.3 N mm/deg
  b.bending_damping_n_m_s_per_rad = 0.05e-3 * 180.0 / M_PI;  // 0.05 N mm s/deg
  b.cord_damping_n_s_per_m = 20.0;
  return b;
}

inline PulleySpec toothed(const std::string& name, int teeth, double x, double y) {
  PulleySpec p;
  p.name = name;
  p.teeth = teeth;
  p.center_m = {x, y};
  p.tip_land_m = 6.525e-3;
  p.inertia_kg_m2 = 1e-3;
  return p;
}

inline PulleySpec plain_back(const std::string& name, double diameter, double x, double y) {
  PulleySpec p;
  p.name = name;
  p.diameter_m = diameter;
  p.side = PulleySide::kBack;
  p.center_m = {x, y};
  p.inertia_kg_m2 = 2e-4;
  return p;
}

/// Contact laws and integration settings at the configuration's defaults.
inline ContactSpec default_contact() {
  ContactSpec c;
  c.flank_stiffness_n_per_m = 5e5;
  c.flank_damping_n_s_per_m = 50.0;
  c.radial_stiffness_n_per_m = 1e6;
  c.radial_damping_n_s_per_m = 1000.0;
  c.back_stiffness_n_per_m = 1e6;
  c.back_damping_n_s_per_m = 490.0;
  c.friction_coefficient = 0.3;
  c.stick_damping_n_s_per_m = 100.0;
  c.force_height_m = 1.44e-3;
  c.force_angle_rad = 0.175;
  c.flank_angle_rad = 0.35;
  c.backlash_m = 0.2e-3;
  c.tip_clearance_m = 0.2e-3;
  return c;
}

inline SimulationSpec default_simulation() {
  SimulationSpec s;
  s.settle_revolutions = 2.0;
  s.record_revolutions = 2.0;
  s.sample_rate_hz = 20000.0;
  s.relative_tolerance = 1e-5;
  s.absolute_tolerance_m = 1e-8;
  s.velocity_tolerance_m_per_s = 1e-4;
  s.max_order = 2;
  s.max_step_s = kMaxStepLimit;
  s.jacobian_cj_change = 0.5;
  s.min_step_growth = 1.5;
  return s;
}

// A belt on a 22-tooth crank turning at `rpm` and a 48-tooth cam 310 mm above it on a
// slide that sets 300 N.
inline ModelSpec crank_cam(const BeltSpec& belt, double rpm) {
  ModelSpec spec;
  spec.belt = belt;
  spec.pulleys = {toothed("crank", 22, 0.0, 0.0), toothed("cam", 48, 0.0, 0.31)};
  spec.pulleys[0].drive_speed_rad_per_s = rpm * M_PI / 30.0;
  spec.pulleys[1].mount = MountKind::kSlide;
  spec.pulleys[1].slide_direction = {0.0, 1.0};
  spec.pulleys[1].slide_travel_m = 0.05;
  spec.preload = {300.0, "cam"};
  spec.contact = default_contact();
  spec.simulation = default_simulation();
  return spec;
}

}  // namespace beltcore::testing
