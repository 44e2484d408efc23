#pragma once
/// Closed forms for belt spans and meshing (math utilities: plain numbers, SI).

namespace beltcore {

/// Natural frequency of mode n of a stationary string (paper eq. 2):
/// f_n = n / (2 l) sqrt(T / rho). length_m > 0, tension_n >= 0, rho > 0. Hz.
double string_frequency_hz(int mode, double length_m, double tension_n,
                           double mass_per_length_kg_per_m);

/// Natural frequency of mode n of an axially moving string at speed v
/// (Archibald & Emslie 1958, Mote 1966): f_n = n / (2 l) c (1 - v^2 / c^2), c = sqrt(T / rho).
/// Returns 0 at and above the critical speed v = c. Hz.
double moving_string_frequency_hz(int mode, double length_m, double tension_n,
                                  double mass_per_length_kg_per_m, double speed_m_per_s);

/// Tension that gives a stationary string of length l the frequency f in mode n
/// (inverse of paper eq. 2; what sonic tension meters compute): T = rho (2 l f / n)^2. N.
double string_tension_from_frequency(double length_m, double frequency_hz,
                                     double mass_per_length_kg_per_m, int mode = 1);

/// Impact velocity of a pulley tooth tip on the belt land (paper eq. 1, Kubo et al.),
/// closed form v = z m w sin((pi - h/m) / z), m = p / pi. pitch_m and tip_land_m (h,
/// tooth thickness on the pitch circle) in m, speed in rad/s. m/s.
double impact_velocity_m_per_s(int teeth, double pitch_m, double tip_land_m,
                               double speed_rad_per_s);

/// The first `terms` (1..3) terms of the series of paper eq. 1, for checking the closed
/// form: (pi - h/m) m w - (pi - h/m)^3 m w / (6 z^2) + (pi - h/m)^5 m w / (120 z^4). m/s.
double impact_velocity_series_m_per_s(int teeth, double pitch_m, double tip_land_m,
                                      double speed_rad_per_s, int terms);

}  // namespace beltcore
