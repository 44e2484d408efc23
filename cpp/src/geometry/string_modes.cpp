#include "beltcore/geometry/string_modes.hpp"

#include <cmath>

#include "beltcore/common/error.hpp"

namespace beltcore {

double string_frequency_hz(int mode, double length_m, double tension_n,
                           double mass_per_length_kg_per_m) {
  BELTCORE_DEMAND(mode >= 1 && length_m > 0.0 && tension_n >= 0.0 && mass_per_length_kg_per_m > 0.0,
                  "string_frequency_hz arguments");
  return mode / (2.0 * length_m) * std::sqrt(tension_n / mass_per_length_kg_per_m);
}

double moving_string_frequency_hz(int mode, double length_m, double tension_n,
                                  double mass_per_length_kg_per_m, double speed_m_per_s) {
  const double c2 = tension_n / mass_per_length_kg_per_m;
  const double ratio = speed_m_per_s * speed_m_per_s / c2;
  if (!(ratio < 1.0)) return 0.0;
  return string_frequency_hz(mode, length_m, tension_n, mass_per_length_kg_per_m) * (1.0 - ratio);
}

double string_tension_from_frequency(double length_m, double frequency_hz,
                                     double mass_per_length_kg_per_m, int mode) {
  BELTCORE_DEMAND(mode >= 1, "mode must be >= 1");
  const double c = 2.0 * length_m * frequency_hz / mode;
  return mass_per_length_kg_per_m * c * c;
}

double impact_velocity_m_per_s(int teeth, double pitch_m, double tip_land_m,
                               double speed_rad_per_s) {
  const double module = pitch_m / M_PI;
  return teeth * module * speed_rad_per_s * std::sin((M_PI - tip_land_m / module) / teeth);
}

double impact_velocity_series_m_per_s(int teeth, double pitch_m, double tip_land_m,
                                      double speed_rad_per_s, int terms) {
  BELTCORE_DEMAND(terms >= 1 && terms <= 3, "terms in 1..3");
  const double module = pitch_m / M_PI;
  const double a = M_PI - tip_land_m / module;
  const double z2 = static_cast<double>(teeth) * teeth;
  const double base = module * speed_rad_per_s;
  double v = a * base;
  if (terms >= 2) v -= std::pow(a, 3) * base / (6.0 * z2);
  if (terms >= 3) v += std::pow(a, 5) * base / (120.0 * z2 * z2);
  return v;
}

}  // namespace beltcore
