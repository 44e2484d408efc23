#pragma once
/// Lagrangian-to-Eulerian stage: the belt's transverse motion at points fixed in the
/// global frame, as a laser vibrometer sees it (paper, "Lagrangian to Eulerian"), and its
/// complex amplitudes at the analysis frequencies.
///
/// Each free span gets probes on its static line: the span of the fulcrum path of the
/// assembled model at rest (the pitch line through the chain's fulcrum circles, pulley
/// centres as solved). A probe at distance s from the span's start records, at every
/// output time, the pitch line's transverse displacement from that line and the normal
/// velocity of the belt material passing it. The pitch line is the chain of joint points
/// (each the midpoint of two adjacent elements' fulcrums; of the land-resolved belt, of two
/// adjacent links' ends); it is interpolated between the
/// joints passing the probe by the cubic through the four nearest (in the coordinate
/// along the span), so waves of k pitch < 0.8 are resolved to about 1 %. Positive is
/// toward the belt's tooth side (left of the running direction). When idlers or
/// tensioners move, the probe line stays the static one.

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "beltcore/march/simulate.hpp"
#include "beltcore/model/belt_model.hpp"

namespace beltcore {

/// Probes of one free span (SI).
struct SpanProbes {
  int from = 0;                                       ///< pulley the span leaves
  int to = 0;                                         ///< pulley it arrives on
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();  ///< static line start (tangent point)
  Eigen::Vector2d end_m = Eigen::Vector2d::Zero();    ///< static line end
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();   ///< unit, positive transverse sense
  double length_m = 0.0;                              ///< static line length
  std::vector<double> position_m;                     ///< (probes) distance from start_m
  std::vector<double> point_m;                        ///< (probes x 2) global x, y
  std::vector<double> displacement_m;                 ///< (samples x probes)
  std::vector<double> velocity_m_per_s;               ///< (samples x probes)
  /// (frequencies x probes) complex amplitudes X, x(t) ~ c + Re(X exp(i 2 pi f t)).
  std::vector<std::complex<double>> displacement_amplitude_m;
  std::vector<std::complex<double>> velocity_amplitude_m_per_s;
  int probes() const { return static_cast<int>(position_m.size()); }
};

/// Probe positions along a span of length_m: every spacing_m, centred on the span
/// (one probe at the middle if the span is shorter than spacing_m), m.
std::vector<double> probe_positions(double length_m, double spacing_m);

/// The static lines of the model's free spans (one per span, in belt order).
std::vector<SpanProbes> span_lines(const BeltModel& model);

/// Checks, before a run, that the record simulate() will produce resolves every
/// analysis frequency (one whole period, below Nyquist). Throws InputError.
void check_sampling(const BeltModel& model);

/// Samples every free span of the model over the result's time grid, with probes every
/// spec.acoustics.probe_spacing_m, and computes the amplitudes at
/// spec.acoustics.analysis_frequencies_hz. Throws InputError for an analysis frequency
/// the record cannot resolve.
std::vector<SpanProbes> sample_spans(const BeltModel& model, const SimulationResult& result);

/// The same for given lines (start_m, end_m, normal, length_m and position_m set) and
/// tooth states (samples x teeth x 6, as in SimulationResult) of a chain of elements
/// with the model's element geometry; used by sample_spans and by verification.
void sample_lines(std::vector<SpanProbes>& lines, const ElementGeometry& element, int teeth,
                  const std::vector<double>& time_s, const std::vector<double>& tooth_state,
                  const std::vector<double>& analysis_frequencies_hz);

/// The same for a chain of `count` links, link k of the geometry links[k mod links.size()]
/// (the land-resolved belt's, BeltModel::link_geometry), with their states (samples x count
/// x 6): the joint points are those between consecutive links.
void sample_lines(std::vector<SpanProbes>& lines, const std::vector<ElementGeometry>& links,
                  int count, const std::vector<double>& time_s,
                  const std::vector<double>& tooth_state,
                  const std::vector<double>& analysis_frequencies_hz);

}  // namespace beltcore
