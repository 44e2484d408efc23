#include "beltcore/geometry/layout_json.hpp"

#include <cmath>

namespace beltcore {

using nlohmann::json;

namespace {
json mm2(const Eigen::Vector2d& v) { return json::array({v.x() * 1e3, v.y() * 1e3}); }
json optional_number(const std::optional<double>& x, double scale = 1.0) {
  return x ? json(*x * scale) : json(nullptr);
}
constexpr double kDeg = 180.0 / M_PI;
constexpr double kRpm = 30.0 / M_PI;
}  // namespace

json layout_report_to_json(const ModelSpec& spec, const LayoutReport& report) {
  json pulleys = json::array();
  for (const PulleyLayout& p : report.pulleys) {
    pulleys.push_back(
        {{"name", p.name},
         {"teeth", p.teeth},
         {"side", p.side == PulleySide::kTeeth ? "teeth" : "back"},
         {"center_mm", mm2(p.center_m)},
         {"pitch_diameter_mm", p.pitch_diameter_m * 1e3},
         {"outer_diameter_mm", 2e3 * p.outer_radius_m},
         {"path_diameter_mm", 2e3 * p.path_radius_m},
         {"wrap_deg", p.wrap_rad * kDeg},
         {"teeth_in_mesh", optional_number(p.teeth_in_mesh)},
         {"speed_rpm", p.speed_rad_per_s * kRpm},
         {"impact_velocity_mm_per_s", optional_number(p.impact_velocity_m_per_s, 1e3)},
         {"load_torque_nm", p.load_torque_n_m},
         {"hub_load_n", p.hub_load_n}});
  }
  json spans = json::array();
  for (const SpanLayout& s : report.spans) {
    spans.push_back({{"from", spec.pulleys[s.from].name},
                     {"to", spec.pulleys[s.to].name},
                     {"start_mm", mm2(s.start_m)},
                     {"end_mm", mm2(s.end_m)},
                     {"length_mm", s.length_m * 1e3},
                     {"tension_n", s.tension_n},
                     {"critical_speed_m_per_s", s.critical_speed_m_per_s},
                     {"frequencies_hz", s.frequencies_hz},
                     {"frequencies_moving_hz", s.frequencies_moving_hz}});
  }
  json resonances = json::array();
  for (const Resonance& r : report.resonances) {
    const SpanLayout& s = report.spans[r.span];
    resonances.push_back({{"span", spec.pulleys[s.from].name + "->" + spec.pulleys[s.to].name},
                          {"mode", r.mode},
                          {"mode_frequency_hz", r.mode_frequency_hz},
                          {"meshing_frequency_hz", r.forcing_frequency_hz},
                          {"separation_percent", r.separation_percent}});
  }
  json adjustment = nullptr;
  if (report.adjustment) {
    const PreloadAdjustment& a = *report.adjustment;
    const bool slide = spec.pulleys[a.pulley].mount == MountKind::kSlide;
    adjustment = {{"pulley", spec.pulleys[a.pulley].name},
                  {"mount", slide ? "slide" : "eccentric"},
                  {"nominal_center_mm", mm2(a.nominal_center_m)},
                  {"solved_center_mm", mm2(a.solved_center_m)},
                  {"moved_mm", (a.solved_center_m - a.nominal_center_m).norm() * 1e3}};
    if (slide) {
      adjustment["slide_offset_mm"] = a.travel * 1e3;
      adjustment["slide_direction"] = json::array({a.direction.x(), a.direction.y()});
    } else {
      adjustment["eccentric_angle_deg"] = a.travel * kDeg;
    }
  }
  const ToothSection& t = report.tooth;
  return {{"belt_teeth", spec.belt.teeth},
          {"belt_length_mm", report.belt_length_m * 1e3},
          {"path_length_mm", report.path_length_m * 1e3},
          {"strain_percent", report.strain * 100.0},
          {"preload_tension_n", report.preload_tension_n},
          {"string_tension_n", report.string_tension_n},
          {"bending_length_mm", report.bending_length_m * 1e3},
          {"belt_speed_m_per_s", report.belt_speed_m_per_s},
          {"meshing_frequency_hz", report.meshing_frequency_hz},
          {"bending_damping_nmms_per_deg", report.bending_damping_n_m_s_per_rad * 1e3 / kDeg},
          {"bending_loss_factor_at_meshing", report.bending_loss_factor_at_meshing},
          {"driver", spec.pulleys[report.driver].name},
          {"tooth",
           {{"mass_g", t.mass_kg * 1e3},
            {"inertia_kg_mm2", t.inertia_kg_m2 * 1e6},
            {"centroid_above_pitch_line_mm", t.centroid_offset_m * 1e3},
            {"section_area_mm2", t.area_m2 * 1e6},
            {"body_thickness_mm", t.body_thickness_m * 1e3},
            {"density_kg_per_m3", t.density_kg_per_m3}}},
          {"preload_adjustment", adjustment},
          {"pulleys", pulleys},
          {"spans", spans},
          {"resonances", resonances},
          {"warnings", report.warnings}};
}

}  // namespace beltcore
