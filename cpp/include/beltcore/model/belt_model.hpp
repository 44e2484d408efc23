#pragma once
/// Model assembly: from the resolved spec to the tooth-chain multibody system and its
/// initial state (docs/code-layout.md, "Conventions": the model is built once; the state
/// lives in the integrator's vectors and the contact modes in the contact elements).
///
/// The belt is a closed chain of N L rigid links, L per pitch (BeltSpec::model): the
/// paper's model has one, the element; the land-resolved belt has the tooth over its root
/// width b and then land_segments segments of the land (link_sections()). Link k of the
/// chain is link k mod L of pitch k / L.
///
/// Bodies: the links 0..N L-1 in the chain's order (free x, y, theta; tooth i is link i L),
/// so that the iteration matrix keeps the chain's block-tridiagonal form
/// (integrator/chain_factor.hpp), then the pulleys N L..N L+P-1 on fixed centres (the
/// solved layout), their rotation prescribed when speed-driven and free (with inertia)
/// otherwise. Elements, in this order: N L cord joints (link k's front point to link
/// k+1's rear, zero-length isotropic spring EA L / p: a stiff penalty revolute whose
/// stiffness is the cord's own over its share of the pitch), N L bending springs, the
/// link-pulley contacts (contact_link, contact_pulley), then the load torques.
///
/// The land-resolved belt's bending: the land is a beam of bending stiffness EI = k_h (p -
/// b), k_h the paper's hinge stiffness (BeltSpec::bending_stiffness_n_m_per_rad), so that
/// its compliance per pitch is the paper's 1 / k_h; the tooth is rigid. Each hinge carries
/// the land length between the middles of its two links (half a segment next to a tooth,
/// a segment between two segments): stiffness EI over that length. Its damping is the
/// paper's hinge damping converted the same way. The cord's axial spring EA / p per pitch
/// is shared by its L joints in series (each EA L / p), and its damping likewise.

#include <memory>
#include <vector>

#include "beltcore/dynamics/multibody.hpp"
#include "beltcore/dynamics/tooth_contact.hpp"
#include "beltcore/geometry/layout.hpp"
#include "beltcore/geometry/tooth_section.hpp"
#include "beltcore/model/chain_placement.hpp"
#include "beltcore/spec/model_spec.hpp"

namespace beltcore {

/// The relaxation's end: Newton iterations taken, the largest generalized force left
/// (N, or N m on rotations) and whether it converged: below kRelaxTolerance, or stopped
/// falling below kRelaxFloorCeiling (the rounding floor, see kRelaxStallIterations).
struct RelaxReport {
  int iterations = 0;
  double residual = 0.0;
  bool converged = false;
};
inline constexpr int kRelaxIterations = 400;
inline constexpr double kRelaxTolerance = 1e-7;
/// The rounding floor. The generalized forces are sums of element forces of order the
/// tension, whose stiffness grows with the land resolution (each land joint's EA (m + 1) /
/// p), so rounding in the coordinates leaves a residual that no Newton step removes: about
/// 1.3e-7 N with 8 segments a land, 2.4e-7 N with 16, above kRelaxTolerance. There the
/// iterations random-walk until one falls below it by chance (8 segments: 20-37
/// iterations, where the floor is reached in about 10) or run all kRelaxIterations (16
/// segments: every relaxation, 98 s of paper-layout-3's static stage). So the
/// relaxation also ends, converged, once its residual is below kRelaxFloorCeiling and has
/// not halved for kRelaxStallIterations iterations. 1e-5 N is far below anything the
/// static state is read for (a tooth's contact moves 1e-11 m under it; the static tension
/// is settled to kSettleTolerance, 3 mN at 300 N). The paper's chain, whose Newton
/// iterations converge quadratically to about 1e-8 N, never stalls.
inline constexpr double kRelaxFloorCeiling = 1e-5;
inline constexpr int kRelaxStallIterations = 5;
/// A static stage whose last relaxation ends unconverged with a generalized force above
/// this fraction of the tension (N, or N m on rotations) is refused: the run would start
/// from a chain far from rest. Stiff contacts do it: the paper's chain at 100 N on seats
/// of 1e9 N/m without friction wanders for all kRelaxIterations, 3e5 N left. A smaller
/// residual left unconverged is reported (static_relaxation_converged) and the run goes on.
inline constexpr double kRelaxRefuseFraction = 1e-2;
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
  bool settled = false;                    ///< its tension stopped changing (kSettleTolerance)
  double settle_change_n = 0.0;            ///< its change in the last round, N
  int preload_iterations = 0;              ///< the adjuster's steps (0 without an adjuster)
  std::vector<Eigen::Vector2d> centers_m;  ///< (P) pulley centres (adjuster re-solved)
  double driver_speed_rad_per_s = 0.0;     ///< mean, in the belt's running sense
  int first_joint = 0, first_bending = 0, first_contact = 0, first_load = 0;
  int links_per_pitch = 1;                     ///< L
  std::vector<LinkSection> links;              ///< (L) each link of a pitch
  std::vector<ElementGeometry> link_geometry;  ///< (L) their contact geometry
  /// (contacts) chain link and pulley of each contact element first_contact + c.
  std::vector<int> contact_link, contact_pulley;
  /// (N x P) contact element of each tooth (link 0 of each pitch) with each pulley.
  std::vector<int> tooth_contact;
  std::unique_ptr<MultibodySystem> system;
  std::vector<double> y0;   ///< initial state
  std::vector<double> yp0;  ///< initial derivatives (consistent)

  /// Body index of pulley j.
  int pulley_body(int j) const { return teeth * links_per_pitch + j; }
  /// Body index of tooth i (0..N - 1).
  int tooth_body(int i) const { return i * links_per_pitch; }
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

/// The same for the land-resolved belt (BeltModelKind::kLand): the circles on which its
/// links' ends (on the cord) lie at `tension_n` (N), each link's chord (its length and the
/// stretch of the joint after it, one pitch of them into pitch_chords, m), and each pulley's
/// contact geometry: the circle on which the unstretched links' polygon wraps as much belt
/// per radian as the pulley's pitch line, the tip land (toothed) where the land segments'
/// ends lie on it, the groove where the tooth's root does; elsewhere the surface where
/// the segments' backs or the teeth's tips lie; each raised by its seat compression at the
/// layout's static tension (land_seat_compression_m).
std::vector<PathCircle> land_chain_geometry(const ModelSpec& spec, const LayoutReport& layout,
                                            const std::vector<Eigen::Vector2d>& centers,
                                            double tension_n, std::vector<double>* pitch_chords,
                                            std::vector<PulleyContactGeometry>* contact);

/// Radial compression of the land-resolved belt's contacts on pulley j at a tension (m): the
/// radial load of a pitch, 2 T sin(angle / 2), on the pitch's land points (toothed), its
/// tooth tip (plain pulley, teeth side) or its links' back points, whose stiffnesses add up
/// to the paper's element's (link_contact_law).
double land_seat_compression_m(const ModelSpec& spec, int pulley, double tension_n);

/// The contact law of link `s` of a pitch (link_sections()) against a pulley of `kind`.
/// The spec's radial and back stiffness and damping are per contact point of the paper's
/// element, which has two land or two back points a pitch: a belt of so many N/m per
/// pitch. The land-resolved belt keeps that belt: its land segments share the two land
/// points' stiffness and damping by their length over the land (p - b), and all its links
/// the two back points' by their length over the pitch, so a pitch seats as deep as the
/// paper's element whatever the resolution (per point the stiffness would otherwise grow
/// with the land's segments, and with it the seat and the land's contact frequencies).
/// Flanks, tip and plain-pulley tips, and the paper's element itself, keep the law as given.
ContactLaw link_contact_law(const ContactLaw& law, const std::vector<LinkSection>& links, int s,
                            ContactKind kind);

/// The contact geometry of each link of a pitch (link_sections()): the paper's element, or
/// the land-resolved belt's tooth (over its root width, fulcrum offset 0) and segments
/// (no tooth), each with its own centroid.
std::vector<ElementGeometry> link_geometries(const BeltSpec& belt);

/// Appends the belt's cord joints, then its bending springs (as many: `links`, or links - 1
/// for an open chain), to `elements`, for a chain of `links` links, link k of the type k mod
/// link_geometry.size() (one pitch of them, link_sections()) on body k; closed, the last link
/// joins the first one full turn round.
void add_cord_elements(const BeltSpec& belt, const std::vector<ElementGeometry>& link_geometry,
                       int links, bool closed,
                       std::vector<std::unique_ptr<ForceElement>>& elements);

/// Moves the free coordinates of y (positions; velocities are zeroed) to the static
/// equilibrium of `sys` at t = 0 by Newton iterations on the element stiffness, at most
/// kRelaxIterations, until the residual is below kRelaxTolerance or stalls at the
/// rounding floor (kRelaxFloorCeiling). Bodies 0..links-1 are belt links no longer than
/// the pitch (m), the next `pulleys` the pulleys. `chain_blocks`: the Newton steps by the
/// chain's 3 x 3 blocks (integrator/chain_factor.hpp: the land-resolved paper-layout-3
/// settles in 0.32 s, in 2.7 s by sparse LU) rather than by a general sparse LU, which the
/// paper's chain keeps: with friction the equilibrium reached depends on the Newton path
/// (where the contacts stick), so another solver's rounding moves the paper's pinned
/// results (a tooth load by 3 %).
RelaxReport relax_to_equilibrium(MultibodySystem& sys, std::vector<double>& y, int links,
                                 int pulleys, double pitch, bool chain_blocks = false);

/// Mean cord tension over the joints on free spans (the first elements are the joints, one
/// after each of the placement's fulcrums), N.
double mean_span_tension(MultibodySystem& sys, const std::vector<double>& y,
                         const std::vector<Eigen::Vector2d>& centers,
                         const ChainPlacement& placement);

/// Runs the layout stage and assembles the model. Throws InputError for bad input.
std::unique_ptr<BeltModel> assemble(const ModelSpec& spec);

}  // namespace beltcore
