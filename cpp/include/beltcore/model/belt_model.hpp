#pragma once
/// Model assembly: from the resolved spec to the tooth-chain multibody system and its
/// initial state (../shared/STYLE.md item 2: the model is built once; the state lives in
/// the integrator's vectors and the contact modes in the contact elements).
///
/// Bodies: belt elements 0..N-1 (free x, y, theta), then the pulleys N..N+P-1 on fixed
/// centres (the solved layout), their rotation prescribed when speed-driven and free
/// (with inertia) otherwise. Elements, in this order: N cord joints (element i's front
/// fulcrum to element i+1's rear, zero-length isotropic spring EA / pitch: a stiff penalty
/// revolute whose stiffness is the cord's own), N bending springs, N x P tooth-pulley
/// contacts (index first_contact + i P + j), then the load torques.

#include <memory>
#include <vector>

#include "beltcore/dynamics/multibody.hpp"
#include "beltcore/dynamics/tooth_contact.hpp"
#include "beltcore/geometry/layout.hpp"
#include "beltcore/model/chain_placement.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace beltcore {

/// The relaxation's end: Newton iterations taken and the largest generalized force left
/// (N, or N m on rotations); converged when below kRelaxTolerance.
struct RelaxReport {
  int iterations = 0;
  double residual = 0.0;
};
inline constexpr int kRelaxIterations = 400;
inline constexpr double kRelaxTolerance = 1e-7;
/// The static stage relaxes the chain, re-anchoring its sticking points each time, at
/// most this many times, until the span tension changes by less than this fraction (1e-5:
/// 3 mN at 300 N, a tenth of the adjuster's tolerance).
inline constexpr int kSettleRounds = 30;
inline constexpr double kSettleTolerance = 1e-5;
/// The preload adjuster: secant steps on the relaxed static tension, at most this many,
/// until within this fraction of the preload. A run whose adjuster ends more than
/// kPreloadLimit of the preload away is refused.
inline constexpr int kPreloadIterations = 20;
inline constexpr double kPreloadTolerance = 1e-4;
inline constexpr double kPreloadLimit = 1e-2;

/// The assembled model.
struct BeltModel {
  ModelSpec spec;
  LayoutReport layout;
  ElementGeometry element;
  ChainPlacement placement;
  int teeth = 0;                           ///< belt elements N
  int pulleys = 0;                         ///< P
  int driver = 0;                          ///< index of the speed-driven pulley
  std::vector<int> pulley_sense;           ///< (P) +1 teeth side (counter-clockwise), -1 back
  std::vector<double> pulley_phase_rad;    ///< (P) initial angle
  double chain_speed_m_per_s = 0.0;        ///< mean speed of the fulcrums along the spans
  double static_tension_n = 0.0;           ///< cord tension of the placed chain, k (chord - pitch)
  RelaxReport static_relaxation;           ///< the last static relaxation (of static_tension_n)
  int settle_rounds = 0;                   ///< relaxations of the last static stage
  int preload_iterations = 0;              ///< the adjuster's steps (0 without an adjuster)
  std::vector<Eigen::Vector2d> centers_m;  ///< (P) pulley centres (adjuster re-solved)
  double driver_speed_rad_per_s = 0.0;     ///< mean, in the belt's running sense
  int first_joint = 0, first_bending = 0, first_contact = 0, first_load = 0;
  std::unique_ptr<MultibodySystem> system;
  std::vector<double> y0;   ///< initial state
  std::vector<double> yp0;  ///< initial derivatives (consistent)

  /// Body index of pulley j.
  int pulley_body(int j) const { return teeth + j; }
  /// The contact element of tooth i with pulley j.
  const ToothPulleyContact& contact(int i, int j) const;
};

/// The contact geometry of each pulley and the fulcrum circles and chords of the chain placed on
/// it at `tension_n` (N). The pulleys' geometry is their own, independent of the tension: each
/// carries the unstretched chain on the circle whose polygon wraps as much belt per radian as
/// the pulley's pitch line (toothed: the chain pitch circle, one groove per element), its lands
/// (or backs, or tips) raised by their seat compression at the layout's static tension (the
/// belt's PLD and back thickness are the seated ones). The chain placed at `tension_n` sits on
/// the circles where the contacts carry it with their compression at that tension; stretched, its
/// elements subtend a little more than a groove each.
std::vector<PathCircle> chain_geometry(const ModelSpec& spec, const LayoutReport& layout,
                                       const std::vector<Eigen::Vector2d>& centers,
                                       double tension_n, Chords* chords,
                                       std::vector<PulleyContactGeometry>* contact);

/// Moves the free coordinates of y (positions; velocities are zeroed) to the static
/// equilibrium of `sys` at t = 0 by Newton iterations on the element stiffness, at most
/// kRelaxIterations. Bodies 0..teeth-1 are belt elements of the given pitch (m), the rest
/// pulleys.
RelaxReport relax_to_equilibrium(MultibodySystem& sys, std::vector<double>& y, int teeth,
                                 double pitch);

/// Mean cord tension over the joints on free spans (first N elements are the joints), N.
double mean_span_tension(MultibodySystem& sys, const std::vector<double>& y, int teeth,
                         const std::vector<Eigen::Vector2d>& centers,
                         const ChainPlacement& placement);

/// Runs the layout stage and assembles the model. Throws InputError for bad input.
std::unique_ptr<BeltModel> assemble(const ModelSpec& spec);

}  // namespace beltcore
