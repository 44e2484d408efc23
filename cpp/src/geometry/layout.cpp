#include "beltcore/geometry/layout.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "beltcore/common/error.hpp"
#include "beltcore/geometry/string_modes.hpp"

namespace beltcore {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kMinWrapRad = M_PI / 180.0;  // 1 degree
constexpr double kMinTeethInMesh = 6.0;
constexpr double kResonanceBandPercent = 10.0;
constexpr int kMaxAvoidableMode = 3;

std::string mm(double metres) { return format_number(metres * 1e3) + " mm"; }
std::string deg(double radians) { return format_number(radians * 180.0 / M_PI) + " deg"; }
std::string pulley_key(int i) { return "pulley[" + std::to_string(i) + "]"; }
std::string quoted(const std::string& s) { return "'" + s + "'"; }

double pitch_radius(const BeltSpec& belt, const PulleySpec& p) {
  return p.teeth * belt.pitch_m / kTwoPi;
}

double outer_radius(const BeltSpec& belt, const PulleySpec& p) {
  return p.toothed() ? pitch_radius(belt, p) - belt.pitch_line_differential_m : 0.5 * p.diameter_m;
}

// Radius of the belt's pitch line where it wraps the pulley.
double path_radius(const BeltSpec& belt, const PulleySpec& p) {
  if (p.side == PulleySide::kBack) return outer_radius(belt, p) + belt.pitch_line_to_back_m;
  if (p.toothed()) return pitch_radius(belt, p);
  // Teeth on a plain pulley: the tooth tips touch it.
  return 0.5 * p.diameter_m + belt.tooth_height_m + belt.pitch_line_differential_m;
}

std::vector<Eigen::Vector2d> nominal_centers(const ModelSpec& spec) {
  std::vector<Eigen::Vector2d> centers;
  for (const PulleySpec& p : spec.pulleys) centers.push_back(p.center_m);
  return centers;
}

// The belt's contact arc on pulley i, rad. A turn just short of 360 deg is a small
// negative wrap: the belt bends away from the pulley and does not touch it (no real wrap
// exceeds 359 deg: that needs a pulley inside another).
double contact_wrap(const BeltPath& path, int i) {
  return path.wrap[i] > kTwoPi - kMinWrapRad ? path.wrap[i] - kTwoPi : path.wrap[i];
}

// Checks that hold for any candidate centres; returns the path or throws InputError.
BeltPath feasible_path(const ModelSpec& spec, const std::vector<Eigen::Vector2d>& centers) {
  const int n = static_cast<int>(spec.pulleys.size());
  // Pulleys overlapping.
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double distance = (centers[j] - centers[i]).norm();
      const double needed =
          outer_radius(spec.belt, spec.pulleys[i]) + outer_radius(spec.belt, spec.pulleys[j]);
      if (distance < needed) {
        throw InputError(pulley_key(j) + ".center_mm",
                         "pulley " + quoted(spec.pulleys[j].name) + " overlaps pulley " +
                             quoted(spec.pulleys[i].name) +
                             ": centre distance must be >= the sum of their radii, " + mm(needed),
                         mm(distance));
      }
    }
  }
  // Tangents.
  BeltPath path;
  try {
    path = compute_belt_path(path_circles(spec, centers));
  } catch (const NoTangentError& e) {
    throw InputError(pulley_key(e.to) + ".center_mm",
                     "no belt span from " + quoted(spec.pulleys[e.from].name) + " to " +
                         quoted(spec.pulleys[e.to].name) +
                         " with these sides: centre distance must exceed " + mm(std::abs(e.delta)),
                     mm(e.distance));
  }
  // Wraps (contact_wrap).
  for (int i = 0; i < n; ++i) {
    const double wrap = contact_wrap(path, i);
    if (wrap < kMinWrapRad) {
      throw InputError(pulley_key(i),
                       "wrap angle on " + quoted(spec.pulleys[i].name) + " must be >= 1 deg",
                       deg(wrap));
    }
  }
  // Closure: a simple loop turns once, counter-clockwise.
  if (std::abs(path.signed_wrap_sum - kTwoPi) > 1e-6) {
    std::string wraps;
    for (int i = 0; i < n; ++i) {
      wraps += (i ? ", " : "") + spec.pulleys[i].name + " " + deg(path.wrap[i]);
    }
    throw InputError("pulley",
                     "the belt does not close round the pulleys in this order and with these "
                     "sides: signed wraps must sum to 360 deg, they sum to " +
                         deg(path.signed_wrap_sum),
                     wraps);
  }
  return path;
}

// Further checks on the final geometry.
void check_clearances(const ModelSpec& spec, const std::vector<Eigen::Vector2d>& centers,
                      const BeltPath& path) {
  const int n = static_cast<int>(spec.pulleys.size());
  for (const PathSpan& span : path.spans) {
    for (int k = 0; k < n; ++k) {
      if (k == span.from || k == span.to) continue;
      const Eigen::Vector2d rel = centers[k] - span.start;
      const bool teeth_face = span.direction.x() * rel.y() - span.direction.y() * rel.x() > 0.0;
      const double half = teeth_face
                              ? spec.belt.tooth_height_m + spec.belt.pitch_line_differential_m
                              : spec.belt.pitch_line_to_back_m;
      const double needed = outer_radius(spec.belt, spec.pulleys[k]) + half;
      const double distance = point_segment_distance(centers[k], span.start, span.end);
      if (distance < needed) {
        throw InputError(pulley_key(k) + ".center_mm",
                         "the span from " + quoted(spec.pulleys[span.from].name) + " to " +
                             quoted(spec.pulleys[span.to].name) + " cuts through pulley " +
                             quoted(spec.pulleys[k].name) + ": its pitch line must pass at least " +
                             mm(needed) + " from the centre",
                         mm(distance));
      }
    }
  }
}

// Static unloaded tension of a path: EA (L - N p) / (N p), p the unstretched pitch.
double geometric_tension(const BeltSpec& belt, double path_length) {
  const double belt_length = belt.teeth * free_pitch_m(belt);
  return belt.cord_stiffness_n * (path_length - belt_length) / belt_length;
}

// Belt the bending stiffness takes at the arrivals and departures of a path at static
// tension `tension_n` (N), m: each pulley's two ends, by the elastica for a belt that
// bends along its length and by the hinge chain's departure for the paper's chain (EI
// is the hinge stiffness times the pitch, physics reference). Where the wrap is shorter
// than two of the elastica's detachment angles the ends overlap and the elastica's form,
// given the angle the wrap has, stands for both models.
// The hinge chain's departure from each pulley at `tension_n` (chain_departure_length;
// empty for a belt that bends along its length). It depends on the pulleys and the tension
// alone, not on where the centres are: the preload search reuses it at each trial centre.
std::vector<double> chain_departures(const ModelSpec& spec, double tension_n) {
  const double pitch = free_pitch_m(spec.belt);
  const double ei = spec.belt.bending_stiffness_n_m_per_rad * pitch;
  std::vector<double> out;
  if (spec.belt.model != BeltModelKind::kPaper || !(ei > 0.0) || !(tension_n > 0.0)) return out;
  for (const PulleySpec& p : spec.pulleys) {
    out.push_back(chain_departure_length(path_radius(spec.belt, p), pitch, ei, tension_n));
  }
  return out;
}

double bending_length(const ModelSpec& spec, const BeltPath& path, double tension_n,
                      const std::vector<double>& chain) {
  const double ei = spec.belt.bending_stiffness_n_m_per_rad * free_pitch_m(spec.belt);
  if (!(ei > 0.0) || !(tension_n > 0.0)) return 0.0;
  const double lambda = std::sqrt(ei / tension_n);
  double total = 0.0;
  for (int i = 0; i < static_cast<int>(spec.pulleys.size()); ++i) {
    const double R = path_radius(spec.belt, spec.pulleys[i]);
    // The detachment angle theta0 (sin(theta0 / 2) = u), at most half the wrap.
    const double free_angle = 2.0 * std::asin(std::min(1.0, lambda / (2.0 * R)));
    const double half_wrap = 0.5 * std::max(contact_wrap(path, i), 0.0);
    const bool use_chain = !chain.empty() && free_angle <= half_wrap;
    total += 2.0 *
             (use_chain ? chain[i] : elastica_departure_length(R, std::min(free_angle, half_wrap)));
  }
  return total;
}

double bending_length(const ModelSpec& spec, const BeltPath& path, double tension_n) {
  return bending_length(spec, path, tension_n, chain_departures(spec, tension_n));
}

// Static tension of fixed centres: the belt, stretched by T / EA and bent at the
// departures, fills the path: EA (L + B(T) - N p) / (N p) = T. B falls with T, slowly
// against the stretch's rate, so the fixed point converges by secants in a few steps.
double static_tension(const ModelSpec& spec, const BeltPath& path) {
  auto excess = [&](double t) {
    return geometric_tension(spec.belt, path.length + bending_length(spec, path, t)) - t;
  };
  double t0 = geometric_tension(spec.belt, path.length);
  double f0 = excess(t0);
  double t1 = t0 + f0;
  double f1 = excess(t1);
  for (int it = 0; it < 50 && std::abs(f1) > 1e-9 * (1.0 + std::abs(t1)) && f1 != f0; ++it) {
    const double t2 = t1 - f1 * (t1 - t0) / (f1 - f0);
    t0 = t1, f0 = f1, t1 = t2;
    f1 = excess(t1);
  }
  return t1;
}

// Preload solve: move the adjusted pulley until the static tension is reached.
PreloadAdjustment solve_preload(const ModelSpec& spec, std::vector<Eigen::Vector2d>& centers) {
  const int k = find_pulley(spec, spec.preload.adjust);
  const PulleySpec& p = spec.pulleys[k];
  PreloadAdjustment adj;
  adj.pulley = k;
  adj.nominal_center_m = p.center_m;
  const double target = spec.belt.teeth * free_pitch_m(spec.belt) *
                        (1.0 + spec.preload.tension_n / spec.belt.cord_stiffness_n);
  const double t = spec.preload.tension_n;
  const std::vector<double> chain = chain_departures(spec, t);

  // Position of the adjusted centre for travel parameter q.
  Eigen::Vector2d direction = p.slide_direction;
  if (p.mount == MountKind::kSlide && direction.norm() == 0.0) {
    // Default: along the hub load, where the path length grows fastest (t_in - t_out).
    const BeltPath nominal = feasible_path(spec, centers);
    const int n = static_cast<int>(spec.pulleys.size());
    direction = nominal.spans[(k + n - 1) % n].direction - nominal.spans[k].direction;
  }
  if (p.mount == MountKind::kSlide) {
    if (direction.norm() < 1e-12) {
      throw InputError(pulley_key(k) + ".slide_direction", "must not be zero", "[0, 0]");
    }
    direction.normalize();
    adj.direction = direction;
  }
  auto place = [&](double q) -> Eigen::Vector2d { return adjusted_center(p, direction, q); };
  // f(q) = path length - target, or NaN where the geometry is infeasible.
  auto residual = [&](double q) -> double {
    std::vector<Eigen::Vector2d> trial = centers;
    trial[k] = place(q);
    try {
      const BeltPath path = feasible_path(spec, trial);
      return path.length + bending_length(spec, path, t, chain) - target;
    } catch (const InputError&) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  };

  // Scan the travel for sign changes, then bisect each bracket.
  const bool slide = p.mount == MountKind::kSlide;
  const int samples = slide ? 800 : 720;
  const double lo = slide ? -p.slide_travel_m : 0.0;
  const double hi = slide ? p.slide_travel_m : kTwoPi;
  double best_q = 0.0;
  double best_distance = std::numeric_limits<double>::infinity();
  double f_min = std::numeric_limits<double>::infinity();
  double f_max = -std::numeric_limits<double>::infinity();
  double q_prev = lo;
  double f_prev = residual(lo);
  for (int s = 1; s <= samples; ++s) {
    const double q = lo + (hi - lo) * s / samples;  // exact grid, not accumulated
    const double f = residual(q);
    if (!std::isnan(f)) {
      f_min = std::min(f_min, f);
      f_max = std::max(f_max, f);
    }
    if (!std::isnan(f) && !std::isnan(f_prev) && ((f_prev <= 0.0) != (f <= 0.0))) {
      double a = q_prev, b = q, fa = f_prev;
      for (int it = 0; it < 200 && b - a > 1e-13 * (1.0 + std::abs(b)); ++it) {
        const double m = 0.5 * (a + b);
        const double fm = residual(m);
        if (std::isnan(fm)) break;
        if ((fa <= 0.0) == (fm <= 0.0)) {
          a = m;
          fa = fm;
        } else {
          b = m;
        }
      }
      const double root = 0.5 * (a + b);
      const double distance = (place(root) - p.center_m).norm();
      if (distance < best_distance) {
        best_distance = distance;
        best_q = root;
      }
    }
    q_prev = q;
    f_prev = f;
  }
  if (!std::isfinite(best_distance)) {
    const std::string range =
        std::isfinite(f_min)
            ? "the static tension ranges from " +
                  format_number(geometric_tension(spec.belt, f_min + target)) + " to " +
                  format_number(geometric_tension(spec.belt, f_max + target)) + " N over it"
            : "no position in it gives a feasible belt path";
    const std::string travel = slide ? "its slide (+-" + mm(p.slide_travel_m) + ")"
                                     : "its eccentric (radius " + mm(p.eccentric_radius_m) + ")";
    throw InputError(
        "preload.tension_n",
        "cannot be reached by moving " + quoted(p.name) + " on " + travel + ": " + range,
        format_number(spec.preload.tension_n) + " N");
  }
  centers[k] = place(best_q);
  adj.travel = best_q;
  adj.solved_center_m = centers[k];
  return adj;
}

}  // namespace

// Belt a homogeneous beam's bending takes at one arrival or departure of a pulley of
// radius R under tension T, against the string path over the same centres, with its
// detachment angle theta0 (at most half the wrap). A belt of bending stiffness EI leaves
// the pulley before the string's tangent point, where its curvature has fallen to 1/R,
// and runs on to its span along the decaying elastica; the line of action lies
// EI / (2 T R) outside the circle. Exactly for the planar elastica (lambda^2 = EI / T,
// u = lambda / (2 R) = sin(theta0 / 2)),
//     dL = 2 R [2 u - asin(u) - u sqrt(1 - u^2)] = lambda^3 / (12 R^2) (1 + 3 lambda^2 / (80 R^2) +
//     ...),
// the offsets of the lines of action cancelling to first order against the wraps that
// stay on R (checked against a boundary-value solution of the elastica round two
// pulleys to 1e-8 for lambda / R up to 0.3; docs/tension.md). A wrap shorter than the two
// detachment angles 2 * 2 asin(u) touches at a point: the angle it has is shared out.
double elastica_departure_length(double R, double theta0) {
  const double u = std::sin(0.5 * theta0);
  return 2.0 * R * (2.0 * u - std::asin(u) - u * std::sqrt(1.0 - u * u));
}

// The same for the paper's hinge chain: rigid links of pitch p, hinge springs EI / p,
// the hinges seated on a circle of radius R at the polygon's angle a = 2 asin(p / (2 R))
// until the chain lifts off. A free hinge i carries the moment of the span's tension,
// (EI / p) theta_i = T w_i, w_i its depth under the line of action, so that
// w_{i+1} - (2 + beta) w_i + w_{i-1} = 0 (beta = p^2 / lambda^2) and w_i = w_j r^(i - j),
// r + 1 / r = 2 + beta. The last seated hinge j, whose seated chord runs at phi above the
// line, then sits w_j = p phi / (beta + 1 - r) under it and bends by theta_j = beta w_j / p;
// it is the earliest hinge whose bend stays within the polygon's (theta_j <= a: the next
// link does not press into the pulley; at the limit the seat's reaction at j vanishes).
// Against the same chain without stiffness, which leaves at the hinge j0 nearest the
// string's tangent point, the far span's hinges sit further back by
//     dL = R sin psi_j0 - R sin psi_j - p (j0 - j) + p phi_j^2 / (2 (1 - r^2)),
// phi_j = w_j (1 - r) / p the first free link's angle (linear in the angles of the free
// chain, quadratic in its length: within 0.5 % of an exact shooting solution of the
// hinges at the paper's stiffness, and the elastica's dL as p / lambda -> 0). dL depends
// on where the chain's hinges sit on the pulley (by a factor of ten over a pitch on 22
// teeth at 300 N); the layout stage takes its mean over that phase, as the running belt
// does (docs/tension.md).
double chain_departure_length(double R, double pitch, double ei, double tension) {
  const double a = 2.0 * std::asin(std::min(1.0, pitch / (2.0 * R)));
  const double beta = tension * pitch * pitch / ei;
  const double r = 1.0 + 0.5 * beta - std::sqrt(beta + 0.25 * beta * beta);
  // The phase: hinge j0 at psi0 from the string's tangent point, psi0 in [-a/2, a/2),
  // sampled at the midpoints of kPhases equal parts (dL jumps where j changes, so the
  // midpoint rule's error is about that jump over kPhases: 0.2 % at 256).
  constexpr int kPhases = 256;
  double total = 0.0;
  for (int n = 0; n < kPhases; ++n) {
    const double psi0 = ((n + 0.5) / kPhases - 0.5) * a;
    int lift = 0;  // j0 - j
    double w = 0.0;
    for (int k = 0; k < 1000; ++k) {
      const double phi = 0.5 * a - (psi0 - k * a);
      const double depth = pitch * phi / (beta + 1.0 - r);
      if (k > 0 && beta * depth / pitch > a) break;
      lift = k;
      w = depth;
    }
    const double phi_j = w * (1.0 - r) / pitch;
    total += R * std::sin(psi0) - R * std::sin(psi0 - lift * a) - pitch * lift +
             0.5 * pitch * phi_j * phi_j / (1.0 - r * r);
  }
  return total / kPhases;
}

Eigen::Vector2d adjusted_center(const PulleySpec& p, const Eigen::Vector2d& direction,
                                double travel) {
  if (p.mount == MountKind::kSlide) return p.center_m + travel * direction;
  BELTCORE_DEMAND(p.mount == MountKind::kEccentric, "adjusted_center of a fixed pulley");
  return p.eccentric_pivot_m +
         p.eccentric_radius_m * Eigen::Vector2d(std::cos(travel), std::sin(travel));
}

double wrap_radius_m(const BeltSpec& belt, const PulleySpec& pulley) {
  return path_radius(belt, pulley);
}

double seat_compression_m(const ModelSpec& spec, int pulley, double tension_n, double chord_m) {
  const PulleySpec& p = spec.pulleys[pulley];
  const ContactSpec& c = spec.contact;
  if (p.side == PulleySide::kTeeth && p.toothed()) {
    // Two land points per element, each radial through its point, psi = pi / z off the
    // bisector: each carries F / (2 cos psi) of the element's radial load F = 2 T sin psi.
    const double psi = M_PI / p.teeth;
    return tension_n * std::tan(psi) / c.radial_stiffness_n_per_m;
  }
  // Elsewhere the chord's half-angle on the pitch-line circle sets the load.
  const double half = std::asin(std::min(1.0, chord_m / (2.0 * path_radius(spec.belt, p))));
  const double load = 2.0 * tension_n * std::sin(half);
  // The back at both fulcrums (two points), or the tooth tip (one).
  return p.side == PulleySide::kBack ? load / (2.0 * c.back_stiffness_n_per_m)
                                     : load / c.back_stiffness_n_per_m;
}

std::vector<PathCircle> path_circles(const ModelSpec& spec,
                                     const std::vector<Eigen::Vector2d>& centers) {
  std::vector<PathCircle> circles;
  for (std::size_t i = 0; i < spec.pulleys.size(); ++i) {
    const PulleySpec& p = spec.pulleys[i];
    circles.push_back(
        {centers[i], path_radius(spec.belt, p), p.side == PulleySide::kTeeth ? 1 : -1});
  }
  return circles;
}

LayoutReport analyze_layout(const ModelSpec& spec) {
  validate(spec);
  const BeltSpec& belt = spec.belt;
  const int n = static_cast<int>(spec.pulleys.size());
  LayoutReport report;
  report.belt_length_m = belt.teeth * free_pitch_m(belt);  // unstretched
  report.tooth = tooth_section(belt);

  // Path and preload.
  std::vector<Eigen::Vector2d> centers = nominal_centers(spec);
  if (!spec.preload.adjust.empty()) report.adjustment = solve_preload(spec, centers);
  const BeltPath path = feasible_path(spec, centers);
  check_clearances(spec, centers, path);
  report.path_length_m = path.length;
  report.strain = (path.length - report.belt_length_m) / report.belt_length_m;
  if (report.strain < 0.0) {
    throw InputError(
        "belt.teeth",
        "the belt (" + std::to_string(belt.teeth) + " x " + mm(belt.pitch_m) +
            (belt.measuring_tension_n > 0.0 ? " at " + format_number(belt.measuring_tension_n) +
                                                  " N, " + mm(report.belt_length_m) + " unstretched"
                                            : " = " + mm(report.belt_length_m)) +
            ") is longer than the pulley path (" + mm(path.length) + "): it would hang slack",
        std::to_string(belt.teeth));
  }
  // The static tension: the preload where an adjuster sets it, else what the belt length
  // gives on the fixed centres.
  report.preload_tension_n =
      report.adjustment ? spec.preload.tension_n : static_tension(spec, path);
  report.bending_length_m = bending_length(spec, path, report.preload_tension_n);
  report.string_tension_n = geometric_tension(belt, path.length);
  if (spec.preload.adjust.empty() && spec.preload.tension_n > 0.0 &&
      std::abs(report.preload_tension_n - spec.preload.tension_n) > 0.05 * spec.preload.tension_n) {
    report.warnings.push_back("preload.tension_n: the geometry gives " +
                              format_number(report.preload_tension_n) + " N, not the " +
                              format_number(spec.preload.tension_n) +
                              " N asked (set preload.adjust to move a pulley)");
  }
  if (report.strain > 0.01) {
    report.warnings.push_back("belt strain " + format_number(report.strain * 100.0) +
                              " % exceeds 1 %: check the tooth count against the layout");
  }

  // Kinematics: the driver sets the belt speed; every pulley turns at v / R.
  report.driver = driver_index(spec);
  const std::vector<PathCircle> circles = path_circles(spec, centers);
  report.belt_speed_m_per_s =
      *spec.pulleys[report.driver].drive_speed_rad_per_s * circles[report.driver].radius;
  report.meshing_frequency_hz = report.belt_speed_m_per_s / belt.pitch_m;
  if (belt.bending_loss_factor > 0.0 && !(report.meshing_frequency_hz > 0.0)) {
    throw InputError("belt.bending_loss_factor",
                     "needs a moving belt: it sets the bending damping at the meshing frequency, "
                     "here " +
                         format_number(report.meshing_frequency_hz) + " Hz",
                     format_number(belt.bending_loss_factor));
  }
  report.bending_damping_n_m_s_per_rad = bending_damping_at(belt, report.meshing_frequency_hz);
  report.bending_loss_factor_at_meshing = bending_loss_factor_of(
      belt, report.bending_damping_n_m_s_per_rad, report.meshing_frequency_hz);

  // Quasi-static span tensions: across pulley i the tension steps by Q_i / R_i (no
  // friction); the driver closes the balance. The constant is fixed by the belt length
  // (fixed centres): sum of segment length x tension stays preload x path length, with
  // the tension on an arc taken as the mean of its two spans.
  std::vector<double> step(n, 0.0);
  double delivered = 0.0;  // sum over the driven pulleys of Q_i / R_i
  for (int i = 0; i < n; ++i) {
    if (i == report.driver) continue;
    step[i] = spec.pulleys[i].load_torque_n_m / circles[i].radius;
    delivered += step[i];
  }
  step[report.driver] = -delivered;
  std::vector<double> tension(n, 0.0);  // tension of span i (leaving pulley i)
  for (int s = 1; s < n; ++s) {
    const int i = (report.driver + s) % n;
    tension[i] = tension[(i + n - 1) % n] + step[i];
  }
  double weighted = 0.0;
  for (int i = 0; i < n; ++i) {
    weighted += tension[i] * path.spans[i].length +
                circles[i].radius * path.wrap[i] * 0.5 * (tension[(i + n - 1) % n] + tension[i]);
  }
  const double shift = report.preload_tension_n - weighted / path.length;
  for (double& t : tension) t += shift;

  // Pulleys.
  for (int i = 0; i < n; ++i) {
    const PulleySpec& p = spec.pulleys[i];
    PulleyLayout out;
    out.name = p.name;
    out.teeth = p.teeth;
    out.side = p.side;
    out.center_m = centers[i];
    out.pitch_diameter_m = p.toothed() ? 2.0 * pitch_radius(belt, p) : 0.0;
    out.outer_radius_m = outer_radius(belt, p);
    out.path_radius_m = circles[i].radius;
    out.wrap_rad = path.wrap[i];
    out.speed_rad_per_s = report.belt_speed_m_per_s / circles[i].radius;
    out.load_torque_n_m = i == report.driver ? -delivered * circles[i].radius : p.load_torque_n_m;
    const int in = (i + n - 1) % n;
    out.hub_load_n =
        (tension[i] * path.spans[i].direction - tension[in] * path.spans[in].direction).norm();
    if (p.toothed() && p.side == PulleySide::kTeeth) {
      out.teeth_in_mesh = path.wrap[i] * p.teeth / kTwoPi;
      out.impact_velocity_m_per_s =
          impact_velocity_m_per_s(p.teeth, belt.pitch_m, p.tip_land_m, out.speed_rad_per_s);
      if (*out.teeth_in_mesh < kMinTeethInMesh) {
        report.warnings.push_back(pulley_key(i) + ": " + format_number(*out.teeth_in_mesh) +
                                  " teeth in mesh on " + quoted(p.name) +
                                  ", fewer than 6: the teeth may jump under load");
      }
    }
    report.pulleys.push_back(out);
  }

  // Spans: string modes, moving-string modes, nearest mode to the meshing frequency.
  const double rho = belt.mass_per_length_kg_per_m;
  const double v = report.belt_speed_m_per_s;
  for (int i = 0; i < n; ++i) {
    const PathSpan& s = path.spans[i];
    SpanLayout out;
    out.from = s.from;
    out.to = s.to;
    out.start_m = s.start;
    out.end_m = s.end;
    out.length_m = s.length;
    out.tension_n = tension[i];
    const std::string label =
        quoted(spec.pulleys[s.from].name) + " -> " + quoted(spec.pulleys[s.to].name);
    if (tension[i] <= 0.0) {
      report.warnings.push_back("span " + label + ": the static tension " +
                                format_number(tension[i]) +
                                " N is not positive: the loads exceed what the preload carries");
      out.critical_speed_m_per_s = 0.0;
      out.frequencies_hz.assign(kSpanModes, 0.0);
      out.frequencies_moving_hz.assign(kSpanModes, 0.0);
      report.spans.push_back(out);
      continue;
    }
    out.critical_speed_m_per_s = std::sqrt(tension[i] / rho);
    for (int mode = 1; mode <= kSpanModes; ++mode) {
      out.frequencies_hz.push_back(string_frequency_hz(mode, s.length, tension[i], rho));
      out.frequencies_moving_hz.push_back(
          moving_string_frequency_hz(mode, s.length, tension[i], rho, v));
    }
    if (report.meshing_frequency_hz <= 0.0) {
      // A static drive: no meshing, no resonance to report.
    } else if (v >= out.critical_speed_m_per_s) {
      report.warnings.push_back("span " + label + ": the belt speed reaches the critical speed " +
                                format_number(out.critical_speed_m_per_s) + " m/s");
    } else {
      Resonance r;
      r.span = i;
      r.forcing_frequency_hz = report.meshing_frequency_hz;
      // String modes are harmonic (f_n = n f_1), so the nearest one is a rounding,
      // whatever its order (long spans meet the meshing frequency far above mode 10).
      const double f1 = out.frequencies_moving_hz[0];
      r.mode = std::max(1, static_cast<int>(std::lround(r.forcing_frequency_hz / f1)));
      r.mode_frequency_hz = r.mode * f1;
      r.separation_percent =
          (r.mode_frequency_hz - r.forcing_frequency_hz) / r.forcing_frequency_hz * 100.0;
      // Warn only where the coincidence can be designed away: above mode 3 the modes lie
      // closer than 2 x 15 % of the forcing frequency, so one is always near it.
      if (std::abs(r.separation_percent) < kResonanceBandPercent && r.mode <= kMaxAvoidableMode) {
        report.warnings.push_back("span " + label + ": mode " + std::to_string(r.mode) + " at " +
                                  format_number(r.mode_frequency_hz) + " Hz is within 10 % of " +
                                  "the meshing frequency " + format_number(r.forcing_frequency_hz) +
                                  " Hz");
      }
      report.resonances.push_back(r);
    }
    report.spans.push_back(out);
  }
  return report;
}

}  // namespace beltcore
