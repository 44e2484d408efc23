#pragma once
/// The datasets of a run's results, described once: their names, shapes, units and
/// meanings, with the members that hold them. The HDF5 writer (io/results_h5.cpp) writes
/// them from this table, the bindings convert them from it (beltcore._core.simulate), the
/// Python package reads and writes the same names from beltcore._core.result_datasets(),
/// and docs/results.md is generated from it (scripts/results_doc.py).
///
/// A shape is a list of axes: "samples" (the output grid), "teeth", "pulleys", "onsets"
/// (contact onsets recorded), "frequencies" (the analysis frequencies), "probes" (a span's
/// probes), or a fixed length ("6").

#include <array>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "beltcore/march/simulate.hpp"
#include "beltcore/sampling/span_probes.hpp"

namespace beltcore {

/// A SimulationResult member written as a dataset, by element type.
using ResultMember = std::variant<std::vector<double> SimulationResult::*,
                                  std::vector<std::int8_t> SimulationResult::*,
                                  std::vector<std::int32_t> SimulationResult::*>;

/// A dataset at the file's root from the time march's record (SimulationResult).
struct ResultDataset {
  const char* name;         ///< dataset name (and numpy key of beltcore._core.simulate)
  const char* axes;         ///< shape, comma separated ("samples, teeth, 6")
  const char* unit;         ///< SI unit; "" for an index, a flag or mixed units named in it
  const char* description;  ///< what it holds
  /// Results files written by earlier versions may lack it (readers take it when present).
  bool optional;
  ResultMember member;
  /// Stored byte-shuffled and deflated: the datasets that are mostly zeros or small
  /// integers (contact forces and their pulleys), which deflate shrinks many times. The
  /// dense time series (states, tensions, span motion) are stored as they are: deflate
  /// saves them a fifth of their size for most of the file's writing time.
  bool deflate = false;
};

/// The time march's datasets, in the order they are written.
inline const std::array<ResultDataset, 19> kResultDatasets{{
    {"time_s", "samples", "s", "exact uniform grid after the settling revolutions", false,
     &SimulationResult::time_s},
    {"tooth_state", "samples, teeth, 6", "",
     "centre of mass x, y (m), rotation (rad), vx, vy (m/s), omega (rad/s) of every belt "
     "element",
     false, &SimulationResult::tooth_state},
    {"contact_force_n", "samples, teeth, 4", "N",
     "normal contact force on each tooth by kind: flank, tip, land, back", false,
     &SimulationResult::contact_force_n, true},
    {"contact_pulley", "samples, teeth, 4", "", "pulley index each of those acts with, -1 for none",
     false, &SimulationResult::contact_pulley, true},
    {"contact_force_peak_n", "samples, teeth", "N",
     "largest total normal contact force on each tooth since the previous sample (at the "
     "first, its value there), over every state the integration accepted: each step's end "
     "and each restart (files written before it: filled from the samples on loading)",
     false, &SimulationResult::contact_force_peak_n, true},
    {"contact_peak_pulley", "samples, teeth", "",
     "pulley index that peak acted with (the larger part of it), -1 for none", false,
     &SimulationResult::contact_peak_pulley, true},
    {"contact_force_elastic_peak_n", "teeth, pulleys", "N",
     "largest elastic normal force (the contact springs' part -k g, without the dampers') "
     "of each pulley on each tooth over the same states, over the whole record: the load "
     "the tooth's deformation carries, which the damper's spike c v at an onset does not "
     "enter",
     true, &SimulationResult::contact_force_elastic_peak_n, true},
    {"cord_force_n", "samples, teeth", "N", "cord tension at the joint after each tooth", false,
     &SimulationResult::cord_force_n},
    {"pulley_angle_rad", "samples, pulleys", "rad", "rotation of each pulley", false,
     &SimulationResult::pulley_angle_rad},
    {"pulley_speed_rad_per_s", "samples, pulleys", "rad/s", "speed of each pulley", false,
     &SimulationResult::pulley_speed_rad_per_s},
    {"pulley_torque_n_m", "samples, pulleys", "N m", "torque of the belt on each pulley", false,
     &SimulationResult::pulley_torque_n_m},
    {"hub_force_n", "samples, pulleys, 2", "N", "belt force on each hub, x and y", false,
     &SimulationResult::hub_force_n},
    {"energy_j", "samples", "J",
     "kinetic energy of the bodies plus elastic energy of cord, bending and contact springs", false,
     &SimulationResult::energy_j},
    {"onset_time_s", "onsets", "s",
     "every contact point coming into contact from the first sample on, in time order, at "
     "its event: its time",
     true, &SimulationResult::onset_time_s},
    {"onset_tooth", "onsets", "", "tooth index of each onset", true,
     &SimulationResult::onset_tooth},
    {"onset_pulley", "onsets", "", "pulley index of each onset", true,
     &SimulationResult::onset_pulley},
    {"onset_point", "onsets", "",
     "which point: an index into the attribute onset_points (land_rear, land_front, tip, "
     "flank_front, flank_rear, back, plain_tip)",
     true, &SimulationResult::onset_point},
    {"onset_strike", "onsets", "",
     "1: a strike, no other point of that tooth touched that pulley just before (an "
     "engagement, or the return after a rebound); 0: a further point touching",
     true, &SimulationResult::onset_strike},
    {"onset_speed_m_per_s", "onsets", "m/s",
     "closing speed -dgap/dt at the onset (>= 0): the impact speed of the paper's eq. 1", true,
     &SimulationResult::onset_speed_m_per_s},
}};

/// The dataset of the analysis frequencies, at the file's root (the spec's
/// acoustics.analysis_frequencies_hz).
struct FrequencyDataset {
  const char* name;
  const char* axes;
  const char* unit;
  const char* description;
};
inline constexpr FrequencyDataset kFrequencyDataset{
    "analysis_frequencies_hz", "frequencies", "Hz",
    "the [acoustics] frequencies at which the span amplitudes are fitted"};

/// A SpanProbes member written as a dataset: a point or vector (2), real arrays, complex
/// amplitudes (written with a trailing axis of two: real, imaginary).
using SpanMember = std::variant<Eigen::Vector2d SpanProbes::*, std::vector<double> SpanProbes::*,
                                std::vector<std::complex<double>> SpanProbes::*>;

/// A dataset of each span's group spans/<i> (one group per free span, in belt order).
struct SpanDataset {
  const char* name;
  const char* axes;  ///< as written: a complex amplitude with its trailing axis of two
  const char* unit;
  const char* description;
  SpanMember member;
};

/// The spans' datasets, in the order they are written.
inline const std::array<SpanDataset, 9> kSpanDatasets{{
    {"start_m", "2", "m", "start of span i's static line (the fulcrum path at rest)",
     &SpanProbes::start_m},
    {"end_m", "2", "m", "end of the static line", &SpanProbes::end_m},
    {"normal", "2", "", "the static line's unit normal, toward the tooth side",
     &SpanProbes::normal},
    {"position_m", "probes", "m",
     "probes every probe_spacing_mm along the static line, centred: distance from its start",
     &SpanProbes::position_m},
    {"point_m", "probes, 2", "m", "each probe's point, x and y", &SpanProbes::point_m},
    {"displacement_m", "samples, probes", "m",
     "pitch line's transverse displacement from the static line at each probe",
     &SpanProbes::displacement_m},
    {"velocity_m_per_s", "samples, probes", "m/s",
     "normal velocity of the belt material at each probe (what a vibrometer sees: "
     "w_t + V w_x)",
     &SpanProbes::velocity_m_per_s},
    {"displacement_amplitude_m", "frequencies, probes, 2", "m",
     "complex amplitude X (real, imaginary) of the displacement, x(t) = mean + Re(X exp(i 2 "
     "pi f t)), fitted over whole periods",
     &SpanProbes::displacement_amplitude_m},
    {"velocity_amplitude_m_per_s", "frequencies, probes, 2", "m/s",
     "complex amplitude of the velocity, likewise", &SpanProbes::velocity_amplitude_m_per_s},
}};

/// Calls visit(name, value, description) for each of a run's solver statistics, in order:
/// the integrator's (IntegratorStats), then the static stage's (SimulationResult). The
/// results file's attribute solver_json and beltcore._core.simulate's "stats" hold them;
/// docs/results.md lists them from here (beltcore._core.solver_statistics()).
template <typename Visit>
void visit_solver_statistics(const SimulationResult& r, Visit&& visit) {
  const IntegratorStats& s = r.stats;
  visit("steps", s.steps, "integration steps taken");
  visit("residual_evaluations", s.residual_evaluations, "evaluations of the DAE residual");
  visit("jacobian_evaluations", s.jacobian_evaluations,
        "iteration-matrix setups (each a Jacobian and a factorisation)");
  visit("jacobian_reuses", s.jacobian_reuses,
        "of the setups, those refreshed for a new step size from the last element "
        "derivatives");
  visit("chain_factorisations", s.chain_factorisations,
        "of the setups, those factorised by 3 x 3 blocks of the tooth chain rather than by "
        "KLU");
  visit("error_test_failures", s.error_test_failures, "steps refused by the error test");
  visit("nonlinear_convergence_failures", s.nonlinear_convergence_failures,
        "steps refused because Newton's iteration did not converge");
  visit("nonlinear_iterations", s.nonlinear_iterations, "Newton iterations");
  visit("events", s.events, "contact events (roots found: onsets, separations, stick-slip)");
  visit("reinitialisations", s.reinitialisations,
        "integrator restarts after an event that changes the equations");
  visit("last_step_s", s.last_step_s, "the last step's size, s");
  visit("wall_s", s.wall_s, "wall time of the time march, s");
  visit("static_relaxation_iterations", r.static_relaxation_iterations,
        "the static stage's relaxation iterations");
  visit("static_relaxation_residual", r.static_relaxation_residual,
        "the largest generalized force the static stage left, N or N m");
  visit("static_relaxation_converged", r.static_relaxation_converged,
        "whether the relaxation converged: that residual below 1e-7, or stalled at the "
        "rounding floor below 1e-5 (`beltcore run` warns when it did not)");
  visit("static_settle_rounds", r.static_settle_rounds,
        "the static stage's settling rounds (relaxations re-anchoring the sticking points)");
  visit("static_settled", r.static_settled,
        "whether the span tension stopped changing (by 1e-5 of itself) within 30 rounds "
        "(`beltcore run` warns when it did not)");
  visit("static_settle_change_n", r.static_settle_change_n,
        "the span tension's change in the last settling round, N");
  visit("preload_steps", r.preload_steps, "the preload adjuster's steps");
}

/// The lengths of a run's axes.
struct ResultSizes {
  std::size_t samples = 0, teeth = 0, pulleys = 0, onsets = 0, frequencies = 0, probes = 0;
};

/// The sizes of a record (probes 0: set them per span).
ResultSizes result_sizes(const SimulationResult& result, std::size_t frequencies);

/// The shape of a dataset of the given axes ("samples, teeth, 6"). Asserts that every axis
/// is known.
std::vector<std::size_t> dataset_shape(const char* axes, const ResultSizes& sizes);

}  // namespace beltcore
