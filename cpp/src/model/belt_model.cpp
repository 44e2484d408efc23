#include "beltcore/model/belt_model.hpp"

#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <utility>

#include "beltcore/common/error.hpp"
#include "beltcore/dynamics/force_elements.hpp"
#include "beltcore/dynamics/planar.hpp"
#include "beltcore/geometry/tooth_section.hpp"
#include "beltcore/integrator/chain_factor.hpp"

namespace beltcore {

const ToothPulleyContact& BeltModel::contact(int i, int j) const {
  return static_cast<const ToothPulleyContact&>(
      *system->elements()[tooth_contact[i * pulleys + j]]);
}

namespace {

// Prescribed rotation of a speed-driven pulley: speed s (W + sum A_k cos(k W t + p_k)).
PrescribedMotion drive_motion(double phase0, int sense, double speed,
                              const std::vector<Harmonic>& harmonics) {
  auto value = [=](double t) {
    double angle = speed * t;
    for (const Harmonic& h : harmonics) {
      const double w = h.order * speed;
      angle += h.amplitude / w * (std::sin(w * t + h.phase_rad) - std::sin(h.phase_rad));
    }
    return phase0 + sense * angle;
  };
  auto rate = [=](double t) {
    double w_total = speed;
    for (const Harmonic& h : harmonics) {
      w_total += h.amplitude * std::cos(h.order * speed * t + h.phase_rad);
    }
    return sense * w_total;
  };
  if (speed == 0.0) return PrescribedMotion::constant(phase0);
  return {value, rate};
}

// Resisting load on a free pulley: torque -s Q(theta), theta = s (phi - phi0) its own
// rotation, Q = Q0 + sum B_k cos(k theta + p_k).
AppliedTorque::Law load_law(double phase0, int sense, double torque,
                            const std::vector<Harmonic>& harmonics) {
  AppliedTorque::Law law;
  law.value = [=](double, double phi, double) {
    const double theta = sense * (phi - phase0);
    double q = torque;
    for (const Harmonic& h : harmonics) q += h.amplitude * std::cos(h.order * theta + h.phase_rad);
    return -sense * q;
  };
  law.d_angle = [=](double, double phi, double) {
    const double theta = sense * (phi - phase0);
    double dq = 0.0;  // dQ/dtheta
    for (const Harmonic& h : harmonics) {
      dq -= h.amplitude * h.order * std::sin(h.order * theta + h.phase_rad);
    }
    return -sense * dq * sense;
  };
  law.d_speed = [](double, double, double) { return 0.0; };
  return law;
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

// Root of f by the secant method from x0, x1; throws if it does not converge.
template <typename F>
double secant_root(const F& f, double x0, double x1, double tolerance) {
  double f0 = f(x0), f1 = f(x1);
  for (int it = 0; it < 60; ++it) {
    if (std::abs(f1) < tolerance) return x1;
    if (f1 == f0) break;
    const double x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
    x0 = x1;
    f0 = f1;
    x1 = x2;
    f1 = f(x1);
  }
  if (std::abs(f1) < 1e3 * tolerance) return x1;
  throw InputError("belt.teeth", "the tooth chain does not close on this layout (closure error " +
                                     format_number(f1 * 1e3) + " mm)");
}

// Solves r(R) = target for the radius R of a fulcrum circle, r increasing in R, by
// bisection in [lo, hi].
template <typename F>
double solve_radius(const F& r, double target, double lo, double hi) {
  for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
    const double mid = 0.5 * (lo + hi);
    (r(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

RelaxReport relax_to_equilibrium(MultibodySystem& sys, std::vector<double>& y, int links,
                                 int pulleys, double pitch, bool chain_blocks) {
  // Newton on the generalized forces at rest, f(q) = 0, modes from the current gaps,
  // with the stiffness K = -df/dq from the same element derivatives as the integrator's
  // Jacobian. A small diagonal shift fixes directions without stiffness (free rotation
  // of the chain round the loop, of idle pulleys).
  const int n = sys.free_count();
  for (int i = n; i < 2 * n; ++i) y[i] = 0.0;
  std::vector<double> yp(2 * n, 0.0), force(n);
  // The stiffness's pattern: the dF/dq block of the system's fixed Jacobian structure and
  // the diagonal, analysed once; each iteration and each shift only factorises, by the
  // chain's 3 x 3 blocks (integrator/chain_factor.hpp) where asked and where that
  // factorisation takes it, else by a sparse LU (analysed at every iteration, the sparse
  // LU was 45 % of a land-resolved run's time).
  std::vector<int> rows, columns;
  BELTCORE_DEMAND(sys.jacobian_structure(rows, columns), "a fixed Jacobian structure");
  std::vector<int> picked;  // entries of the structure in K
  std::vector<Eigen::Triplet<double>> pattern;
  for (std::size_t e = 0; e < rows.size(); ++e) {
    if (rows[e] >= n && columns[e] < n) {
      picked.push_back(static_cast<int>(e));
      pattern.emplace_back(rows[e] - n, columns[e], 0.0);
    }
  }
  for (int i = 0; i < n; ++i) pattern.emplace_back(i, i, 0.0);
  Eigen::SparseMatrix<double> K(n, n);
  K.setFromTriplets(pattern.begin(), pattern.end());
  K.makeCompressed();
  auto slot = [&](int r, int c) { return &K.coeffRef(r, c) - K.valuePtr(); };
  std::vector<std::ptrdiff_t> place(picked.size()), diagonal_place(n);
  for (std::size_t k = 0; k < picked.size(); ++k) {
    place[k] = slot(rows[picked[k]] - n, columns[picked[k]]);
  }
  for (int i = 0; i < n; ++i) diagonal_place[i] = slot(i, i);
  std::vector<sunindextype> pointers(K.outerIndexPtr(), K.outerIndexPtr() + n + 1);
  std::vector<sunindextype> indices(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
  ChainFactor chain;
  const bool chained = chain_blocks && chain.analyse(n, pointers.data(), indices.data());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  bool analysed = false;
  // Solves K step = force for K's current values; false when K is singular.
  auto solve = [&](Eigen::VectorXd& step) {
    step = Eigen::Map<Eigen::VectorXd>(force.data(), n);
    if (chained && chain.factor(K.valuePtr())) {
      chain.solve(step.data());
      return true;
    }
    if (!analysed) lu.analyzePattern(K), analysed = true;
    lu.factorize(K);
    if (lu.info() != Eigen::Success) return false;
    step = lu.solve(step).eval();
    return lu.info() == Eigen::Success;
  };
  std::vector<double> values(rows.size()), stiffness(K.nonZeros());
  // Modes once from the placement: sticking contacts anchor there, which holds the chain
  // (and idle pulleys) tangentially with the placement's uniform tension. Afterwards only
  // the roots that reached zero switch (a contact opening or closing as the chain
  // settles), as the integrator's events do. At rest that includes every slipping point:
  // its root is the slip velocity, zero here, so it sticks again, anchored at the Coulomb
  // limit (its force unchanged). Were it left slipping, its friction would push on at
  // mu N whatever the position: on a plain idler, whose rotation only friction holds,
  // that is a moment without stiffness, and Newton turned the idler on for all its
  // iterations without converging (paper layout 2 at 150 N: 8e-3 N m left after 400).
  // A point left exactly at its limit flips between stick and slip from one iteration to
  // the next; the iterations converge through it.
  sys.initialise_modes(0.0, y.data());
  std::vector<double> roots(sys.root_count());
  std::vector<int> found(sys.root_count());
  RelaxReport report;
  double reference = 0.0;  // the residual that the next must halve (kRelaxStallIterations)
  int stalled = 0;
  for (int iteration = 0; iteration < kRelaxIterations; ++iteration) {
    if (!roots.empty()) {
      sys.roots(0.0, y.data(), yp.data(), roots.data());
      bool any = false;
      for (std::size_t k = 0; k < roots.size(); ++k) {
        found[k] = roots[k] <= 0.0 ? -1 : 0;
        any |= found[k] != 0;
      }
      if (any) sys.handle_event(0.0, found.data(), y.data(), yp.data());
    }
    sys.generalized_forces(0.0, y.data(), force.data());
    double worst = 0.0;
    for (double f : force) worst = std::max(worst, std::abs(f));
    report.iterations = iteration;
    report.residual = worst;
    if (worst < kRelaxTolerance) {
      report.converged = true;
      break;
    }
    if (iteration == 0 || worst < 0.5 * reference) {
      reference = worst;
      stalled = 0;
    } else if (++stalled >= kRelaxStallIterations && worst < kRelaxFloorCeiling) {
      report.converged = true;  // at the rounding floor
      break;
    }
    sys.jacobian_values(0.0, 0.0, y.data(), yp.data(), values.data());
    std::fill(stiffness.begin(), stiffness.end(), 0.0);
    double diagonal = 0.0;
    for (std::size_t k = 0; k < picked.size(); ++k) {
      const int e = picked[k];
      stiffness[place[k]] += values[e];
      if (rows[e] - n == columns[e]) diagonal = std::max(diagonal, std::abs(values[e]));
    }
    // Levenberg-Marquardt: a diagonal shift lambda grows until the step stays within
    // the trust region (no point moving more than 1 mm, the scale of the span's bending
    // deflection near a wrap; modes are re-synchronised every iteration; a
    // rotation moves points by the angle times the body's size). The shift also fixes
    // directions without stiffness (the chain sliding round the loop, idle pulleys).
    auto largest_motion = [&](const Eigen::VectorXd& step) {
      double largest = 0.0;
      for (int body = 0; body < static_cast<int>(sys.bodies().size()); ++body) {
        const double size = body >= links && body < links + pulleys ? 0.1 : pitch;
        for (int k = 0; k < 3; ++k) {
          const int i = sys.free_index(body, k);
          if (i >= 0) largest = std::max(largest, std::abs(step[i]) * (k < 2 ? 1.0 : size));
        }
      }
      return largest;
    };
    Eigen::VectorXd step;
    bool solved = false;
    for (double lambda = 1e-9; lambda < 1.0 && !solved; lambda *= 100.0) {
      std::copy(stiffness.begin(), stiffness.end(), K.valuePtr());
      for (int i = 0; i < n; ++i) K.valuePtr()[diagonal_place[i]] += lambda * diagonal;
      if (!solve(step) || !step.allFinite()) continue;
      solved = largest_motion(step) <= 1e-3;
    }
    if (step.size() != n) break;
    const double largest = largest_motion(step);
    const double scale = largest > 1e-3 ? 1e-3 / largest : 1.0;
    for (int i = 0; i < n; ++i) y[i] += scale * step[i];
  }
  return report;
}

double mean_span_tension(MultibodySystem& sys, const std::vector<double>& y,
                         const std::vector<Eigen::Vector2d>& centers,
                         const ChainPlacement& placement) {
  // Joints more than two pitches from every fulcrum circle are on free spans.
  double sum = 0.0;
  int count = 0;
  double z[kElementInputs], f[6];
  const int joints = static_cast<int>(placement.fulcrums.size());
  for (int i = 0; i < joints; ++i) {
    const Eigen::Vector2d joint = placement.fulcrums[(i + 1) % joints];
    bool free_span = true;
    for (std::size_t j = 0; j < centers.size(); ++j) {
      if ((joint - centers[j]).norm() < placement.circles[j].radius + 2.0 * placement.chords.span) {
        free_span = false;
      }
    }
    if (!free_span) continue;
    sys.element_inputs(i, 0.0, y.data(), z);
    sys.elements()[i]->forces(0.0, z, f);
    sum += std::hypot(f[0], f[1]);
    ++count;
  }
  BELTCORE_DEMAND(count > 0, "a drive without free spans");
  return sum / count;
}

std::vector<PathCircle> chain_geometry(const ModelSpec& spec, const LayoutReport& layout,
                                       const std::vector<Eigen::Vector2d>& centers,
                                       double tension_n, Chords* chords,
                                       std::vector<PulleyContactGeometry>* contact) {
  const BeltSpec& belt = spec.belt;
  const double pitch = free_pitch_m(belt);  // the unstretched link
  const double k_cord = belt.cord_stiffness_n / pitch;
  const double chord = pitch + tension_n / k_cord;
  chords->span = chord;
  chords->wrap.assign(spec.pulleys.size(), 0.0);
  const ContactSpec& c = spec.contact;
  const int P = static_cast<int>(spec.pulleys.size());
  std::vector<PathCircle> circles = path_circles(spec, centers);
  contact->assign(P, PulleyContactGeometry{});
  const double pld = belt.pitch_line_differential_m, back = belt.pitch_line_to_back_m;
  const double h = belt.tooth_height_m;
  for (int j = 0; j < P; ++j) {
    const PulleySpec& p = spec.pulleys[j];
    PulleyContactGeometry& g = (*contact)[j];
    // Half-angle of a chord on a fulcrum circle of radius R.
    auto half = [chord](double R) { return std::asin(std::min(1.0, chord / (2.0 * R))); };
    const double R0 = circles[j].radius;
    // Plain pulleys: the circle on which the unstretched chain's chords p subtend p / R0,
    // its polygon as long per radian as the pitch-line circle.
    const double plain_psi = pitch / (2.0 * R0);
    const double plain_seat = pitch / (2.0 * std::sin(plain_psi));
    // Wrapped chord: the joint's gap vector g cos(psi) must carry the tension.
    auto wrapped = [&](double psi) { return pitch + tension_n / (k_cord * std::cos(psi)); };
    // The belt's PLD and back thickness are its seated ones at the static tension: each
    // surface lies that compression above where the unloaded belt would touch it.
    const double seated = seat_compression_m(spec, j, layout.preload_tension_n,
                                             pitch + layout.preload_tension_n / k_cord);
    if (p.side == PulleySide::kTeeth && p.toothed()) {
      // The pulley's own geometry, independent of the tension: grooves every 2 pi / z, and
      // lands, flanks and groove bottoms where an element at the measuring tension (its
      // pitch p; unstretched when that is 0) seats in one groove
      // (its fulcrums on the chain pitch circle p / (2 sin(pi / z)), docs/model.md,
      // "Pulleys' geometry": the rigid-link chain's pitch circle, which wraps z p per turn
      // as the pitch circle z p / pi does), the lands raised by the seat compression at the
      // static tension.
      g.kind = ContactKind::kToothedTeeth;
      g.teeth = p.teeth;
      const double psi0 = M_PI / p.teeth;
      const double seat = chain_pitch_radius(belt.pitch_m, p.teeth);
      g.land_radius_m = std::hypot(seat * std::sin(psi0), seat * std::cos(psi0) - pld) + seated;
      g.flank_radius_m = seat * std::cos(psi0) - pld;
      g.root_radius_m = g.flank_radius_m - h - c.tip_clearance_m;
      g.backlash_m = c.backlash_m;
      // The stretched chain on it: wrapped chords carry the tension, and the fulcrum circle
      // is where the lands carry the chain with their static compression
      // F / (2 k_radial cos psi) (two land points per element, each radial through its
      // point, psi off the bisector). Each element then subtends a little more than a
      // groove: the chain drifts along the wrap and the flanks and backlash take it up.
      const double cw = wrapped(half(seat));
      chords->wrap[j] = cw;
      const double sink = seat_compression_m(spec, j, tension_n, chord);
      auto land_point = [&](double R) {
        const double a = std::asin(std::min(1.0, cw / (2.0 * R)));
        return std::hypot(R * std::sin(a), R * std::cos(a) - pld);
      };
      circles[j].radius = solve_radius(land_point, g.land_radius_m - sink, 0.5 * seat, 2.0 * seat);
    } else if (p.side == PulleySide::kBack) {
      // The pulley for the chain, as for the toothed ones: an unstretched chain's fulcrums
      // on plain_seat, so that the wrap takes the belt length the layout stage gives it;
      // its surface where the backs of that chain lie (a rigid link cuts inside the arc by
      // about p^2 / (8 R0): 0.36 mm on a 60 mm idler).
      g.kind = ContactKind::kBack;
      g.surface_radius_m =
          std::hypot(plain_seat * std::sin(plain_psi), plain_seat * std::cos(plain_psi) - back) +
          seated;
      chords->wrap[j] = wrapped(half(plain_seat));
      // The stretched chain on it: the pulley is outside the loop, each back point lies
      // `back` inside its fulcrum, on the surface sunk by the seat compression.
      auto fulcrum_to_back = [&](double R) {
        const double psi = half(R);
        return std::hypot(R * std::sin(psi), R * std::cos(psi) - back);
      };
      const double sink = seat_compression_m(spec, j, tension_n, chord);
      circles[j].radius =
          solve_radius(fulcrum_to_back, g.surface_radius_m - sink, g.surface_radius_m,
                       g.surface_radius_m + 2.0 * back + 0.01 * R0);
    } else {
      // Tooth tips (middle of each element) on a plain pulley, its surface where the tips of
      // an unstretched chain on plain_seat lie.
      g.kind = ContactKind::kPlainTeeth;
      g.surface_radius_m = plain_seat * std::cos(plain_psi) - pld - h + seated;
      chords->wrap[j] = wrapped(half(plain_seat));
      auto tip = [&](double R) { return R * std::cos(half(R)) - pld - h; };
      const double sink = seat_compression_m(spec, j, tension_n, chord);
      circles[j].radius = solve_radius(tip, g.surface_radius_m - sink, g.surface_radius_m,
                                       g.surface_radius_m + 2.0 * (pld + h) + 0.01 * R0);
    }
  }
  return circles;
}

double land_seat_compression_m(const ModelSpec& spec, int pulley, double tension_n) {
  const PulleySpec& p = spec.pulleys[pulley];
  const ContactSpec& c = spec.contact;
  const BeltSpec& belt = spec.belt;
  // The radial load of one pitch, 2 T sin(angle / 2) for the angle a pitch wraps, on its
  // land points (two per segment), its tooth tip, or its back points (two per link), whose
  // stiffnesses add up to two points' (link_contact_law).
  const double angle = p.side == PulleySide::kTeeth && p.toothed()
                           ? 2.0 * M_PI / p.teeth
                           : free_pitch_m(belt) / wrap_radius_m(belt, p);
  const double load = 2.0 * tension_n * std::sin(0.5 * angle);
  if (p.side == PulleySide::kTeeth && p.toothed()) {
    return load / (2.0 * c.radial_stiffness_n_per_m);
  }
  return p.side == PulleySide::kBack ? load / (2.0 * c.back_stiffness_n_per_m)
                                     : load / c.back_stiffness_n_per_m;
}

ContactLaw link_contact_law(const ContactLaw& law, const std::vector<LinkSection>& links, int s,
                            ContactKind kind) {
  ContactLaw out = law;
  double pitch = 0.0, land = 0.0;
  for (const LinkSection& l : links) {
    pitch += l.length_m;
    if (!l.tooth) land += l.length_m;
  }
  if (kind == ContactKind::kLand) {
    const double share = links[s].length_m / land;
    out.radial_stiffness_n_per_m *= share;
    out.radial_damping_n_s_per_m *= share;
    out.stick_damping_n_s_per_m *= share;
  } else if (kind == ContactKind::kBack) {  // the paper's one link: a share of exactly 1
    const double share = links[s].length_m / pitch;
    out.back_stiffness_n_per_m *= share;
    out.back_damping_n_s_per_m *= share;
    out.stick_damping_n_s_per_m *= share;
  }
  return out;
}

std::vector<PathCircle> land_chain_geometry(const ModelSpec& spec, const LayoutReport& layout,
                                            const std::vector<Eigen::Vector2d>& centers,
                                            double tension_n, std::vector<double>* pitch_chords,
                                            std::vector<PulleyContactGeometry>* contact) {
  const BeltSpec& belt = spec.belt;
  const ContactSpec& c = spec.contact;
  const std::vector<LinkSection> links = link_sections(belt);
  const int L = static_cast<int>(links.size());
  const double k_joint = belt.cord_stiffness_n * L / free_pitch_m(belt);
  // Each link's chord: its length and the stretch of the joint after it (on the wraps
  // too: a link turns there by about its length over the radius, 0.05 rad for 3 mm on a
  // 60 mm pulley, and its joint's gap vector is shorter than the axial stretch by the
  // cosine, 0.1 %).
  pitch_chords->clear();
  for (const LinkSection& l : links) pitch_chords->push_back(l.length_m + tension_n / k_joint);
  const double b = links[0].length_m, a = links[1].length_m;
  const double a_stretched = (*pitch_chords)[1], b_stretched = (*pitch_chords)[0];
  const double pld = belt.pitch_line_differential_m, back = belt.pitch_line_to_back_m;
  const double h = belt.tooth_height_m;
  const int P = static_cast<int>(spec.pulleys.size());
  std::vector<PathCircle> circles = path_circles(spec, centers);
  contact->assign(P, PulleyContactGeometry{});
  // The angle one pitch of links, stretched to `tension` (N), subtends as chords of a
  // circle of radius R.
  auto pitch_angle = [&](double R, double tension) {
    double angle = 0.0;
    for (const LinkSection& l : links)
      angle += 2.0 * std::asin(std::min(1.0, (l.length_m + tension / k_joint) / (2.0 * R)));
    return angle;
  };
  // A point `depth` inside the middle (x = 0) or the end (x = chord / 2) of a chord of R.
  auto inside_middle = [](double R, double chord, double depth) {
    return R * std::cos(std::asin(std::min(1.0, chord / (2.0 * R)))) - depth;
  };
  auto inside_end = [](double R, double chord, double depth) {
    const double psi = std::asin(std::min(1.0, chord / (2.0 * R)));
    return std::hypot(R * std::sin(psi), R * std::cos(psi) - depth);
  };
  for (int j = 0; j < P; ++j) {
    const PulleySpec& p = spec.pulleys[j];
    PulleyContactGeometry& g = (*contact)[j];
    const double R0 = circles[j].radius;
    const bool meshing = p.side == PulleySide::kTeeth && p.toothed();
    // The pulley's own geometry: the circle on which the links' polygon wraps as much belt
    // per radian as the pitch line (on a toothed pulley a groove per pitch of links at the
    // measuring tension; elsewhere the unstretched links, p_free / R0), its surfaces raised
    // by their seat compression at the static tension.
    const double target = meshing ? 2.0 * M_PI / p.teeth : free_pitch_m(belt) / R0;
    const double measuring = meshing ? belt.measuring_tension_n : 0.0;
    const double seat = solve_radius([&](double R) { return -pitch_angle(R, measuring); }, -target,
                                     0.5 * R0, 2.0 * R0);
    const double seated = land_seat_compression_m(spec, j, layout.preload_tension_n);
    const double sink = land_seat_compression_m(spec, j, tension_n);
    if (meshing) {
      // The land segments' ends on the pulley's tip land, the tooth in its groove: its root
      // (the middle of its chord, PLD inside) seated at flank_radius.
      g.kind = ContactKind::kToothedTeeth;
      g.tooth_lands = false;
      g.teeth = p.teeth;
      const double stretch = belt.measuring_tension_n / k_joint;  // 0 by default
      g.land_radius_m = inside_end(seat, a + stretch, pld) + seated;
      g.flank_radius_m = inside_middle(seat, b + stretch, pld);
      g.root_radius_m = g.flank_radius_m - h - c.tip_clearance_m;
      g.backlash_m = c.backlash_m;
      circles[j].radius = solve_radius([&](double R) { return inside_end(R, a_stretched, pld); },
                                       g.land_radius_m - sink, 0.5 * seat, 2.0 * seat);
    } else if (p.side == PulleySide::kBack) {
      // The backs of every link's ends; the surface where the segments' lie.
      g.kind = ContactKind::kBack;
      g.surface_radius_m = inside_end(seat, a, back) + seated;
      circles[j].radius = solve_radius([&](double R) { return inside_end(R, a_stretched, back); },
                                       g.surface_radius_m - sink, 0.5 * seat, 2.0 * seat);
    } else {
      // The tooth tips on a plain pulley.
      g.kind = ContactKind::kPlainTeeth;
      g.surface_radius_m = inside_middle(seat, b, pld + h) + seated;
      circles[j].radius =
          solve_radius([&](double R) { return inside_middle(R, b_stretched, pld + h); },
                       g.surface_radius_m - sink, 0.5 * seat, 2.0 * seat);
    }
  }
  return circles;
}

std::vector<ElementGeometry> link_geometries(const BeltSpec& belt) {
  const std::vector<LinkSection> links = link_sections(belt);
  ElementGeometry element;
  element.pitch_m = free_pitch_m(belt);
  element.fulcrum_offset_m = belt.fulcrum_offset_m;
  element.centroid_offset_m = tooth_section(belt).centroid_offset_m;
  element.land_m = belt.pitch_line_differential_m;
  element.tooth_height_m = belt.tooth_height_m;
  element.tooth_width_m = belt.tooth_width_m;
  element.back_m = belt.pitch_line_to_back_m;
  std::vector<ElementGeometry> out;
  for (const LinkSection& link : links) {
    ElementGeometry g = element;
    if (belt.model == BeltModelKind::kLand) {
      g.pitch_m = link.length_m;
      g.fulcrum_offset_m = 0.0;
      g.centroid_offset_m = link.centroid_offset_m;
      g.belt_pitch_m = belt.pitch_m;
      if (!link.tooth) g.tooth_height_m = g.tooth_width_m = 0.0;
    }
    out.push_back(g);
  }
  return out;
}

void add_cord_elements(const BeltSpec& belt, const std::vector<ElementGeometry>& link_geometry,
                       int links, bool closed,
                       std::vector<std::unique_ptr<ForceElement>>& elements) {
  const int L = static_cast<int>(link_geometry.size());
  const int hinges = closed ? links : links - 1;
  // Cord joints: link k's front point to link k + 1's rear, on the cord line.
  auto end_point = [&](int s, double side) {
    const ElementGeometry& g = link_geometry[s];
    return Eigen::Vector2d(side * 0.5 * g.pitch_m + g.fulcrum_offset_m, -g.centroid_offset_m);
  };
  for (int k = 0; k < hinges; ++k) {
    elements.push_back(std::make_unique<PointSpringDamper>(
        k, end_point(k % L, 1.0), (k + 1) % links, end_point((k + 1) % L, -1.0),
        belt.cord_stiffness_n * L / free_pitch_m(belt), belt.cord_damping_n_s_per_m * L));
  }
  // Bending springs at the same hinges (the header gives the land's conversion).
  const bool land = belt.model == BeltModelKind::kLand;
  const int segments = L - 1;
  for (int k = 0; k < hinges; ++k) {
    const int s = k % L;
    const double share = !land ? 1.0 : (s == 0 || s == L - 1 ? 2.0 * segments : segments);
    // Angles are continuous around the loop; the last joint closes one full turn.
    const double rest = closed && k == links - 1 ? -2.0 * M_PI : 0.0;
    elements.push_back(std::make_unique<RotarySpringDamper>(
        k, (k + 1) % links, share * belt.bending_stiffness_n_m_per_rad,
        share * belt.bending_damping_n_m_s_per_rad, rest));
  }
}

namespace {

// One assembly (assemble()): the spec, the model being filled in, and what its steps share
// (the chain's sizes, each pulley's meshing teeth, the chain's chords and the pulleys'
// contact geometry at the last placement, the static state). assemble() calls the steps in
// order: the constructor (the layout stage, the links, the pulleys' senses), static_stage
// (the chain placed on the path and relaxed at the preload, the adjuster moved to it) and
// dynamic_system (the system with its loads, from the static state, the belt moving).
class Assembly {
 public:
  Assembly(const ModelSpec& spec, BeltModel& m)
      : spec_(spec), belt_(spec.belt), m_(m), land_(spec.belt.model == BeltModelKind::kLand) {
    m.spec = spec;
    m.layout = analyze_layout(spec);
    m.teeth = belt_.teeth;
    m.pulleys = static_cast<int>(spec.pulleys.size());
    m.driver = m.layout.driver;
    N_ = m.teeth;
    P_ = m.pulleys;
    // The chain's links: their sections and contact geometry (the paper's: the element).
    m.links = link_sections(belt_);
    m.links_per_pitch = static_cast<int>(m.links.size());
    L_ = m.links_per_pitch;
    NL_ = N_ * L_;
    m.link_geometry = link_geometries(belt_);
    m.element = m.link_geometry[0];
    // The pulleys' centres from the layout, their senses and meshing teeth.
    for (const PulleyLayout& p : m.layout.pulleys) centers_.push_back(p.center_m);
    mesh_teeth_.assign(P_, 0);
    for (int j = 0; j < P_; ++j) {
      const PulleySpec& p = spec.pulleys[j];
      m.pulley_sense.push_back(p.side == PulleySide::kTeeth ? 1 : -1);
      if (p.toothed() && p.side == PulleySide::kTeeth) mesh_teeth_[j] = p.teeth;
    }
    const PulleySpec& drv = spec.pulleys[m.driver];
    m.driver_speed_rad_per_s = *drv.drive_speed_rad_per_s;
    // The cords and hinges carry the bending damping the layout stage resolved (a loss
    // factor's equivalent viscous coefficient at the meshing frequency).
    cord_belt_ = belt_;
    cord_belt_.bending_damping_n_m_s_per_rad = m.layout.bending_damping_n_m_s_per_rad;
    cord_belt_.bending_loss_factor = 0.0;
  }

  // Chain placement on the solved path, consistent with the contact geometry: the chord
  // carries the static tension, each fulcrum circle sits where its contacts carry it; then
  // the static equilibrium at the preload, by the adjuster or at the fixed centres.
  void static_stage() {
    centers_now_ = centers_;
    if (m_.layout.adjustment) {
      adjust_preload();
    } else {
      // Fixed centres: the tension closes the polygon, then the chain relaxes.
      double tension = m_.layout.preload_tension_n;
      auto closure = [&](double t) { return closure_of(chain_circles(centers_, t)); };
      tension = secant_root(closure, tension, tension + 1.0, 1e-13);
      m_.static_tension_n = static_tension(centers_now_, tension);
    }
    refuse_unrelaxed(m_.layout.preload_tension_n);
    m_.centers_m = centers_now_;
  }

  // The dynamic system, started from the static equilibrium with the belt moving at the
  // fulcrums' speed along the spans: one chord per tooth passing a toothed driver, else R w.
  void dynamic_system() {
    const double chord = m_.placement.chords.span;
    m_.chain_speed_m_per_s =
        mesh_teeth_[m_.driver] > 0
            ? m_.driver_speed_rad_per_s * mesh_teeth_[m_.driver] * chord / (2.0 * M_PI)
            : m_.driver_speed_rad_per_s * m_.placement.circles[m_.driver].radius;
    m_.system = build_system(centers_now_, true);
    MultibodySystem& sys = *m_.system;
    const int n = sys.free_count();
    m_.y0 = placed_state(sys, m_.chain_speed_m_per_s);
    for (int i = 0; i < n; ++i) m_.y0[i] = static_y_[i];
    sys.initialise_modes(0.0, m_.y0.data());
    m_.yp0 = sys.consistent_derivatives(0.0, m_.y0.data());
  }

 private:
  // The chain's circles, chords and the pulleys' contact geometry for pulley centres and a
  // tension.
  std::vector<PathCircle> chain_circles(const std::vector<Eigen::Vector2d>& at, double tension) {
    return land_ ? land_chain_geometry(spec_, m_.layout, at, tension, &pitch_chords_, &geometry_)
                 : chain_geometry(spec_, m_.layout, at, tension, &chords_, &geometry_);
  }
  // The closure error of the chain on those circles, started at the spec's belt offset
  // (simulation.belt_offset_m: the chain's phase on the path).
  double closure_of(const std::vector<PathCircle>& circles) const {
    const double start = spec_.simulation.belt_offset_m;
    return land_ ? link_closure_error(circles, pitch_chords_, N_, start)
                 : closure_error(circles, chords_, N_, start);
  }

  // Polygon placement for pulley centres and a tension; sets the pulley phases so that a
  // groove of each meshing pulley faces a tooth on it.
  void place(const std::vector<Eigen::Vector2d>& at, double tension) {
    const auto circles = chain_circles(at, tension);
    const double start = spec_.simulation.belt_offset_m;
    m_.placement = land_ ? place_links(circles, pitch_chords_, N_, start)
                         : place_chain(circles, chords_, N_, start);
    m_.pulley_phase_rad.assign(P_, 0.0);
    for (int j = 0; j < P_; ++j) {
      if (mesh_teeth_[j] > 0) m_.pulley_phase_rad[j] = groove_phase(j, at[j]);
    }
  }

  // The phase of meshing pulley j (centre at) that faces its grooves to the wrapped
  // elements. The stretched elements subtend a little more than a groove each: the grooves
  // face the wrapped elements' middles on average, so that the drift is shared out from
  // the middle of the wrap towards both ends.
  double groove_phase(int j, const Eigen::Vector2d& at) const {
    const double groove = 2.0 * M_PI / mesh_teeth_[j];
    const double rf = m_.placement.circles[j].radius;
    bool first = true;
    double reference = 0.0, offset = 0.0;
    int wrapped = 0;
    for (int i = 0; i < N_; ++i) {
      const Eigen::Vector2d fa = m_.placement.fulcrums[i * L_];
      const Eigen::Vector2d fb = m_.placement.fulcrums[(i * L_ + 1) % NL_];
      if (std::abs((fa - at).norm() - rf) > 1e-9 || std::abs((fb - at).norm() - rf) > 1e-9) {
        continue;
      }
      const Eigen::Vector2d mid = 0.5 * (fa + fb) - at;
      const double angle = std::atan2(mid.y(), mid.x());
      if (first) reference = angle, first = false;
      offset += std::remainder(angle - reference, groove);
      ++wrapped;
    }
    return wrapped > 0 ? reference + offset / wrapped : 0.0;
  }

  // The multibody system for pulley centres `at`: the static one (installation: no
  // loads, the driver held) or the dynamic one.
  std::unique_ptr<MultibodySystem> build_system(const std::vector<Eigen::Vector2d>& at,
                                                bool with_loads) {
    std::vector<std::unique_ptr<ForceElement>> elements;
    m_.first_joint = 0;
    m_.first_bending = NL_;
    add_cord_elements(cord_belt_, m_.link_geometry, NL_, true, elements);
    add_contacts(elements);
    m_.first_load = static_cast<int>(elements.size());
    if (with_loads) add_loads(elements);
    return std::make_unique<MultibodySystem>(bodies(at, with_loads), std::move(elements));
  }

  // The links, then the pulleys (centres prescribed at `at`; a driver's rotation held, or
  // driven with loads).
  std::vector<Body> bodies(const std::vector<Eigen::Vector2d>& at, bool with_loads) const {
    std::vector<Body> bodies(NL_ + P_);
    for (int k = 0; k < NL_; ++k) {
      const int i = k / L_, s = k % L_;
      Body& body = bodies[k];
      body.name = "tooth" + std::to_string(i) + (s == 0 ? "" : "." + std::to_string(s));
      body.mass_kg = m_.links[s].mass_kg;
      body.inertia_kg_m2 = m_.links[s].inertia_kg_m2;
    }
    for (int j = 0; j < P_; ++j) {
      const PulleySpec& p = spec_.pulleys[j];
      Body& body = bodies[m_.pulley_body(j)];
      body.name = p.name;
      body.mass_kg = 1.0;  // centre prescribed: the mass does not enter
      body.inertia_kg_m2 = p.inertia_kg_m2;
      body.prescribed[0] = PrescribedMotion::constant(at[j].x());
      body.prescribed[1] = PrescribedMotion::constant(at[j].y());
      if (p.drive_speed_rad_per_s) {
        body.prescribed[2] = with_loads ? drive_motion(m_.pulley_phase_rad[j], m_.pulley_sense[j],
                                                       *p.drive_speed_rad_per_s, p.drive_harmonics)
                                        : PrescribedMotion::constant(m_.pulley_phase_rad[j]);
      }
    }
    return bodies;
  }

  // Contacts: every link with every pulley it can touch (a land segment meets a toothed
  // pulley's tip land and a back pulley; a plain pulley on the teeth side only the tips).
  void add_contacts(std::vector<std::unique_ptr<ForceElement>>& elements) {
    const ContactLaw& law = spec_.contact;  // the force laws, the groove geometry apart
    m_.first_contact = 2 * NL_;
    m_.contact_link.clear();
    m_.contact_pulley.clear();
    m_.tooth_contact.assign(static_cast<std::size_t>(N_) * P_, -1);
    for (int k = 0; k < NL_; ++k) {
      const int s = k % L_;
      for (int j = 0; j < P_; ++j) {
        PulleyContactGeometry g = geometry_[j];
        if (s > 0) {
          if (g.kind == ContactKind::kPlainTeeth) continue;
          if (g.kind == ContactKind::kToothedTeeth) g.kind = ContactKind::kLand;
        }
        if (s == 0) m_.tooth_contact[(k / L_) * P_ + j] = static_cast<int>(elements.size());
        m_.contact_link.push_back(k);
        m_.contact_pulley.push_back(j);
        elements.push_back(
            std::make_unique<ToothPulleyContact>(k, m_.pulley_body(j), m_.link_geometry[s], g,
                                                 link_contact_law(law, m_.links, s, g.kind)));
      }
    }
  }

  // The load torques of the pulleys not driven.
  void add_loads(std::vector<std::unique_ptr<ForceElement>>& elements) const {
    for (int j = 0; j < P_; ++j) {
      const PulleySpec& p = spec_.pulleys[j];
      if (p.drive_speed_rad_per_s || (p.load_torque_n_m == 0.0 && p.load_harmonics.empty())) {
        continue;
      }
      elements.push_back(std::make_unique<AppliedTorque>(
          m_.pulley_body(j), load_law(m_.pulley_phase_rad[j], m_.pulley_sense[j], p.load_torque_n_m,
                                      p.load_harmonics)));
    }
  }

  // Positions of the placed polygon; velocities for a chain speed along the path.
  std::vector<double> placed_state(const MultibodySystem& sys, double chain_speed) const {
    const int n = sys.free_count();
    std::vector<double> y(2 * n, 0.0);
    double theta_previous = 0.0;
    for (int k = 0; k < NL_; ++k) {
      const ElementGeometry& g = m_.link_geometry[k % L_];
      const double cy = g.centroid_offset_m;
      const Eigen::Vector2d fa = m_.placement.fulcrums[k];
      const Eigen::Vector2d fb = m_.placement.fulcrums[(k + 1) % NL_];
      const Eigen::Vector2d va = chain_speed * m_.placement.tangents[k];
      const Eigen::Vector2d vb = chain_speed * m_.placement.tangents[(k + 1) % NL_];
      const double length = (fb - fa).norm();
      const Eigen::Vector2d t = (fb - fa) / length;
      double theta = std::atan2(t.y(), t.x());
      if (k > 0) theta = theta_previous + wrap_angle(theta - theta_previous);
      theta_previous = theta;
      // Rear body point sits half a gap after fulcrum a: origin = mid - offset t.
      const Eigen::Vector2d origin = 0.5 * (fa + fb) - g.fulcrum_offset_m * t;
      const Eigen::Vector2d normal(-t.y(), t.x());
      const Eigen::Vector2d centroid = origin + cy * normal;
      const double omega = (t.x() * (vb - va).y() - t.y() * (vb - va).x()) / length;
      const Eigen::Vector2d arm = centroid - 0.5 * (fa + fb);
      const Eigen::Vector2d velocity = 0.5 * (va + vb) + omega * Eigen::Vector2d(-arm.y(), arm.x());
      const double q[3] = {centroid.x(), centroid.y(), theta};
      const double u[3] = {velocity.x(), velocity.y(), omega};
      const int body = k;  // the links are the first bodies, in the chain's order
      for (int d = 0; d < 3; ++d) {
        y[sys.free_index(body, d)] = q[d];
        y[n + sys.free_index(body, d)] = u[d];
      }
    }
    for (int j = 0; j < P_; ++j) {
      const int idx = sys.free_index(m_.pulley_body(j), 2);
      if (idx < 0) continue;
      const PulleySpec& p = spec_.pulleys[j];
      // A meshing pulley turns one groove per chord passing; a plain one rolls.
      const double rate = mesh_teeth_[j] > 0
                              ? chain_speed * 2.0 * M_PI / (p.teeth * m_.placement.chords.span)
                              : chain_speed / m_.placement.circles[j].radius;
      y[idx] = m_.pulley_phase_rad[j];
      y[n + idx] = m_.pulley_sense[j] * rate;
    }
    return y;
  }

  // Static equilibrium (no loads, at rest) from the placed polygon: its mean span
  // tension is the installation tension of the chain model.
  double static_tension(const std::vector<Eigen::Vector2d>& at, double tension) {
    place(at, tension);
    auto sys = build_system(at, false);
    static_y_ = placed_state(*sys, 0.0);
    // A belt run in after installation: its tension evens out round the loop. Each
    // relaxation anchors the sticking points afresh with no tangential force, so
    // relaxing again releases what friction held in the last; the rounds end when the
    // span tension stops changing (friction-free, the chain's sliding round the loop and
    // a free idler's turning have no stiffness inside the backlash, and Newton wanders).
    double tension_now = 0.0;
    for (int round = 0; round < kSettleRounds; ++round) {
      m_.static_relaxation = relax_to_equilibrium(*sys, static_y_, NL_, P_, belt_.pitch_m, land_);
      const double next = mean_span_tension(*sys, static_y_, at, m_.placement);
      const bool settled = std::abs(next - tension_now) <= kSettleTolerance * next;
      m_.settle_change_n = next - tension_now;
      tension_now = next;
      m_.settle_rounds = round + 1;
      m_.settled = settled;
      if (settled) break;
    }
    return tension_now;
  }

  // The static stage's last relaxation (the adjuster's trials before it may wander) left
  // far from rest, more than kRelaxRefuseFraction of the tension in some generalized
  // force, would start the run from a chain torn by its own contacts: refused, naming the
  // stiffest contact, whose steps' overshoot is what leaves it so.
  void refuse_unrelaxed(double tension) const {
    const RelaxReport& r = m_.static_relaxation;
    if (r.converged || r.residual <= kRelaxRefuseFraction * tension) return;
    const ContactSpec& c = spec_.contact;
    const std::pair<const char*, double> stiffest =
        std::max({std::make_pair("contact.radial_stiffness_n_per_m", c.radial_stiffness_n_per_m),
                  std::make_pair("contact.back_stiffness_n_per_m", c.back_stiffness_n_per_m),
                  std::make_pair("contact.flank_stiffness_n_per_m", c.flank_stiffness_n_per_m)},
                 [](const auto& a, const auto& b) { return a.second < b.second; });
    throw InputError(stiffest.first,
                     "the static stage found no state at rest: " + format_number(r.residual) +
                         " N (or N m) left after " + std::to_string(r.iterations + 1) +
                         " Newton iterations, against " + format_number(tension) +
                         " N of tension (the stiffest contact makes its steps overshoot)",
                     format_number(stiffest.second));
  }

  // Moves the adjuster until the static span tension of the chain equals the preload.
  void adjust_preload() {
    const PreloadAdjustment& adj = *m_.layout.adjustment;
    const PulleySpec& p = spec_.pulleys[adj.pulley];
    const double tension = spec_.preload.tension_n;
    auto error = [&](double q) {
      centers_now_[adj.pulley] = adjusted_center(p, adj.direction, q);
      return static_tension(centers_now_, tension) - tension;
    };
    // First the geometric closure of the ideal polygon, then the relaxed tension.
    auto closure = [&](double q) {
      std::vector<Eigen::Vector2d> at = centers_;
      at[adj.pulley] = adjusted_center(p, adj.direction, q);
      return closure_of(chain_circles(at, tension));
    };
    const double step = p.mount == MountKind::kSlide ? 1e-4 : 1e-3;
    double q = secant_root(closure, adj.travel, adj.travel + step, 1e-13);
    // The relaxed tension's root: a first step on the geometric slope
    // dT/dq = -EA/(N p) d(closure)/dq, then secants. The relaxed chain is softer than the
    // ideal polygon (its teeth settle into the grooves), so the geometric slope alone
    // converges only linearly: it left 0.14 N of 150 N after its 6 steps on paper layout 2.
    const double h = 1e-3 * step;
    const double geometric = -belt_.cord_stiffness_n / (N_ * free_pitch_m(belt_)) *
                             (closure(q + h) - closure(q - h)) / (2.0 * h);
    double slope = geometric;
    double excess = error(q);
    m_.preload_iterations = 0;
    while (m_.preload_iterations < kPreloadIterations &&
           std::abs(excess) > kPreloadTolerance * tension && slope != 0.0) {
      const double q_last = q, excess_last = excess;
      q -= excess / slope;
      excess = error(q);
      ++m_.preload_iterations;
      // The secant, where it is a slope of the geometric one's sign.
      const double secant = (excess - excess_last) / (q - q_last);
      if (std::isfinite(secant) && secant * geometric > 0.0) slope = secant;
    }
    if (!(std::abs(excess) <= kPreloadLimit * tension)) {
      throw InputError("preload.tension_n",
                       "is not reached by the adjuster '" + p.name +
                           "': " + format_number(excess + tension) + " N static tension after " +
                           std::to_string(m_.preload_iterations) + " steps",
                       format_number(tension));
    }
    centers_now_[adj.pulley] = adjusted_center(p, adj.direction, q);
    m_.static_tension_n = excess + tension;
  }

  const ModelSpec& spec_;
  const BeltSpec& belt_;
  BeltSpec cord_belt_;  // belt_ with its bending damping resolved (build_system)
  BeltModel& m_;
  const bool land_;
  int N_ = 0, P_ = 0, L_ = 0, NL_ = 0;        // teeth, pulleys, links per pitch, links
  std::vector<Eigen::Vector2d> centers_;      // the layout's pulley centres
  std::vector<Eigen::Vector2d> centers_now_;  // as the static stage moves the adjuster
  std::vector<int> mesh_teeth_;               // (pulleys) teeth meshing with the belt, or 0
  // At the last chain_circles: the pulleys' contact geometry, the paper's chain's chords
  // and the land-resolved belt's link chords (one pitch).
  std::vector<PulleyContactGeometry> geometry_;
  Chords chords_;
  std::vector<double> pitch_chords_;
  std::vector<double> static_y_;  // the last static equilibrium's state
};

}  // namespace

std::unique_ptr<BeltModel> assemble(const ModelSpec& spec) {
  auto model = std::make_unique<BeltModel>();
  Assembly assembly(spec, *model);  // the layout stage, the links, the pulleys
  assembly.static_stage();          // placed and relaxed at the preload
  assembly.dynamic_system();        // loaded, from the static state, moving
  return model;
}

}  // namespace beltcore
