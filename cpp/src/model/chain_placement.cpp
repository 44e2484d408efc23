#include "beltcore/model/chain_placement.hpp"

#include <cmath>

#include "beltcore/common/error.hpp"

namespace beltcore {

PathWalker::PathWalker(std::vector<PathCircle> circles)
    : circles_(std::move(circles)), path_(compute_belt_path(circles_)) {
  const int n = static_cast<int>(circles_.size());
  double s = 0.0;
  for (int i = 0; i < n; ++i) {
    piece_start_.push_back(s);
    s += circles_[i].radius * path_.wrap[i];
    piece_start_.push_back(s);
    s += path_.spans[i].length;
  }
  piece_start_.push_back(s);
}

int PathWalker::piece_at(double s, double* local) const {
  const double L = length();
  s = std::fmod(s, L);
  if (s < 0.0) s += L;
  int k = 0;
  const int pieces = static_cast<int>(piece_start_.size()) - 1;
  while (k + 1 < pieces && s >= piece_start_[k + 1]) ++k;
  *local = s - piece_start_[k];
  return k;
}

Eigen::Vector2d PathWalker::point(double s) const {
  double local = 0.0;
  const int k = piece_at(s, &local);
  const int i = k / 2;
  const int n = static_cast<int>(circles_.size());
  if (k % 2 == 1) return path_.spans[i].start + local * path_.spans[i].direction;
  // Arc on circle i from the arrival point of span i-1, turning in the circle's sense.
  const PathCircle& c = circles_[i];
  const Eigen::Vector2d start = path_.spans[(i + n - 1) % n].end - c.center;
  const double angle = c.sense * local / c.radius;
  const double ca = std::cos(angle), sa = std::sin(angle);
  return c.center + Eigen::Vector2d(ca * start.x() - sa * start.y(), sa * start.x() + ca * start.y());
}

Eigen::Vector2d PathWalker::tangent(double s) const {
  double local = 0.0;
  const int k = piece_at(s, &local);
  const int i = k / 2;
  if (k % 2 == 1) return path_.spans[i].direction;
  const PathCircle& c = circles_[i];
  const Eigen::Vector2d radial = (point(s) - c.center) / c.radius;
  return c.sense * rot90(radial);
}

int PathWalker::circle_at(double s) const {
  double local = 0.0;
  const int k = piece_at(s, &local);
  return k % 2 == 0 ? k / 2 : -1;
}

namespace {

// Walks `elements` chords of length c from arc length s0; returns the arc lengths.
std::vector<double> walk(const PathWalker& walker, double s0, double c, int elements) {
  std::vector<double> s(elements + 1);
  s[0] = s0;
  for (int i = 0; i < elements; ++i) {
    // The chord to the next point grows with the arc length; arc >= chord, and on
    // circles of radius >= c the arc is below 1.1 chords.
    const Eigen::Vector2d from = walker.point(s[i]);
    double lo = s[i] + c * (1.0 - 1e-12), hi = s[i] + 1.2 * c;
    for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
      const double mid = 0.5 * (lo + hi);
      if ((walker.point(mid) - from).norm() < c) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    s[i + 1] = 0.5 * (lo + hi);
  }
  return s;
}

}  // namespace

ChainPlacement place_chain(const std::vector<PathCircle>& circles, const std::vector<int>& teeth,
                           int elements, double pitch_m, double speed_m_per_s) {
  BELTCORE_DEMAND(circles.size() == teeth.size() && elements > 2, "place_chain arguments");
  std::vector<PathCircle> fulcrum_circles = circles;
  double c = pitch_m;
  std::vector<double> s;
  // Fixed point: the chord sets the chain pitch circles, which set the path, whose
  // closure with N chords sets the chord.
  for (int outer = 0; outer < 20; ++outer) {
    for (std::size_t j = 0; j < circles.size(); ++j) {
      if (teeth[j] > 0) fulcrum_circles[j].radius = c / (2.0 * std::sin(M_PI / teeth[j]));
    }
    const PathWalker walker(fulcrum_circles);
    const double L = walker.length();
    // Closure: the N-th point lands back on the first. Secant on c.
    auto closure = [&](double chord) { return walk(walker, 0.0, chord, elements).back() - L; };
    double c0 = L / elements * 0.999, c1 = L / elements;
    double f0 = closure(c0), f1 = closure(c1);
    for (int it = 0; it < 50 && std::abs(f1) > 1e-13 * L; ++it) {
      const double c2 = c1 - f1 * (c1 - c0) / (f1 - f0);
      c0 = c1;
      f0 = f1;
      c1 = c2;
      f1 = closure(c1);
    }
    const bool settled = std::abs(c1 - c) < 1e-15 * pitch_m;
    c = c1;
    if (settled && outer > 0) break;
  }
  for (std::size_t j = 0; j < circles.size(); ++j) {
    if (teeth[j] > 0) fulcrum_circles[j].radius = c / (2.0 * std::sin(M_PI / teeth[j]));
  }
  const PathWalker walker(fulcrum_circles);
  s = walk(walker, 0.0, c, elements);

  ChainPlacement out;
  out.chord_m = c;
  for (const PathCircle& fc : fulcrum_circles) out.fulcrum_radii_m.push_back(fc.radius);
  for (int i = 0; i < elements; ++i) {
    out.arc_lengths.push_back(s[i]);
    out.fulcrums.push_back(walker.point(s[i]));
    out.velocities.push_back(speed_m_per_s * walker.tangent(s[i]));
  }
  return out;
}

}  // namespace beltcore
