#pragma once
/// The time march (the simulation stage): integrates an assembled model with IDA and samples it on
/// an exact uniform grid after the settling revolutions. Arrays are row-major with the shapes given
/// (samples first).

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "beltcore/integrator/ida_integrator.hpp"
#include "beltcore/model/belt_model.hpp"

namespace beltcore {

/// Contact kinds reported per tooth.
enum ContactOutput { kFlank = 0, kTip = 1, kLand = 2, kBack = 3, kContactKinds = 4 };
/// Their names in outputs (the results file's attribute contact_kinds), in the enum's order.
inline constexpr std::array<const char*, kContactKinds> kContactKindNames = {"flank", "tip", "land",
                                                                             "back"};

/// Sampled results (SI).
struct SimulationResult {
  int teeth = 0;
  int pulleys = 0;
  std::vector<double> time_s;  ///< (samples)
  /// (samples x teeth x 6): centre of mass x, y (m), rotation (rad), vx, vy (m/s), omega.
  std::vector<double> tooth_state;
  /// (samples x links x 6) the same for every link of the land-resolved belt (BeltModel::
  /// links_per_pitch > 1: the span probes' joints); empty for the paper's chain, whose
  /// links are its teeth.
  std::vector<double> link_state;
  /// (samples x teeth x 4) normal contact force by kind (flank, tip, land, back), N.
  std::vector<double> contact_force_n;
  /// (samples x teeth x 4) pulley each force acts with, -1 for none.
  std::vector<std::int8_t> contact_pulley;
  /// (samples x teeth) largest total normal contact force on each tooth since the previous
  /// sample (at the first, its value there), N, over every state the integration accepted
  /// (each IDA step's end and each restart): the engagement impacts, which last a few
  /// microseconds, between the samples too.
  std::vector<double> contact_force_peak_n;
  /// (samples x teeth) pulley that peak acted with (the larger part of it), -1 for none.
  std::vector<std::int8_t> contact_peak_pulley;
  /// (teeth x pulleys) largest elastic normal force, the contact springs' part -k g
  /// without the dampers', of each pulley on each tooth over the record (the same
  /// states as the peak above), N: the load the tooth's deformation carries, which the
  /// onset's damper spike c v does not enter.
  std::vector<double> contact_force_elastic_peak_n;
  /// Contact onsets from the first sample on, in time order (one entry per contact point
  /// that came into contact, at the event located on the march): the time (s), the tooth,
  /// the pulley, the point's kind (ContactPoint), whether it is a strike (1: no other
  /// point of the tooth touched that pulley before; ContactOnset) and its closing speed,
  /// -dgap/dt (m/s, >= 0: the impact speed that the paper's eq. 1 estimates).
  std::vector<double> onset_time_s;
  std::vector<std::int32_t> onset_tooth;
  std::vector<std::int8_t> onset_pulley;
  std::vector<std::int8_t> onset_point;
  std::vector<std::int8_t> onset_strike;
  std::vector<double> onset_speed_m_per_s;
  /// (samples x teeth) cord tension at the joint after each element, N.
  std::vector<double> cord_force_n;
  std::vector<double> pulley_angle_rad;        ///< (samples x pulleys)
  std::vector<double> pulley_speed_rad_per_s;  ///< (samples x pulleys)
  std::vector<double> pulley_torque_n_m;       ///< (samples x pulleys) torque of the belt on it
  std::vector<double> hub_force_n;             ///< (samples x pulleys x 2) belt force on the hub
  /// (samples) kinetic energy of the bodies plus elastic energy of the elements, J
  std::vector<double> energy_j;
  IntegratorStats stats;
  /// The model's static stage (BeltModel): the last relaxation's Newton iterations and
  /// largest generalized force left (N or N m), whether it converged (RelaxReport),
  /// and the preload adjuster's steps (0 without an adjuster).
  int static_relaxation_iterations = 0;
  double static_relaxation_residual = 0.0;
  bool static_relaxation_converged = false;
  /// Its settling rounds (relaxations, re-anchoring the sticking points each time),
  /// whether the span tension stopped changing within kSettleRounds, and its last change, N.
  int static_settle_rounds = 0;
  bool static_settled = false;
  double static_settle_change_n = 0.0;
  int preload_steps = 0;
  double settle_s = 0.0;            ///< discarded transient
  std::vector<double> final_state;  ///< (2 n) integrator state at the last sample
};

/// Progress: simulated time reached and the end time, s.
using Progress = std::function<void(double t, double t_end)>;

/// Integrates from the model's initial state (t = 0) over settle + record revolutions of
/// the driving pulley and samples the record. `interrupted(t)` is polled at every sample
/// and every 200 residual evaluations (see integrate()); progress(t, t_end) likewise.
SimulationResult simulate(BeltModel& model, const Progress& progress = {},
                          const std::function<bool(double)>& interrupted = {});

/// Integrates over [0, t_end_s] and samples every dt_s from t_first_s (for verification
/// runs that need other windows than the spec's).
SimulationResult simulate_window(BeltModel& model, double t_first_s, double dt_s, long samples,
                                 const Progress& progress = {},
                                 const std::function<bool(double)>& interrupted = {});

}  // namespace beltcore
