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
  return c.center +
         Eigen::Vector2d(ca * start.x() - sa * start.y(), sa * start.x() + ca * start.y());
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
// Arc length of the point one chord after s.
double next_point(const PathWalker& walker, double s, double chord) {
  // The chord to a later point grows with arc length; the arc is at least the chord
  // and, on circles larger than the chord, below 1.2 chords.
  const Eigen::Vector2d from = walker.point(s);
  double lo = s + chord * (1.0 - 1e-12), hi = s + 1.2 * chord;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((walker.point(mid) - from).norm() < chord) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}
}  // namespace

std::vector<double> walk_chords(const PathWalker& walker, const Chords& chords, int elements,
                                double start) {
  std::vector<double> s(elements + 1);
  s[0] = start;
  for (int i = 0; i < elements; ++i) {
    // On an arc, try the arc's chord; keep it if the next point stays on that arc.
    const int circle = walker.circle_at(s[i]);
    if (circle >= 0 && chords.wrap[circle] > 0.0) {
      const double candidate = next_point(walker, s[i], chords.wrap[circle]);
      if (walker.circle_at(candidate) == circle && candidate < start + walker.length()) {
        s[i + 1] = candidate;
        continue;
      }
    }
    s[i + 1] = next_point(walker, s[i], chords.span);
  }
  return s;
}

double closure_error(const std::vector<PathCircle>& fulcrum_circles, const Chords& chords,
                     int elements, double start) {
  const PathWalker walker(fulcrum_circles);
  return walk_chords(walker, chords, elements, start).back() - start - walker.length();
}

double chain_pitch_radius(double chord, int teeth) {
  return chord / (2.0 * std::sin(M_PI / teeth));
}

ChainPlacement place_chain(const std::vector<PathCircle>& fulcrum_circles, const Chords& chords,
                           int elements, double start) {
  BELTCORE_DEMAND(elements > 2 && chords.span > 0.0, "place_chain arguments");
  const PathWalker walker(fulcrum_circles);
  const std::vector<double> s = walk_chords(walker, chords, elements, start);
  ChainPlacement out;
  out.chords = chords;
  out.circles = fulcrum_circles;
  for (int i = 0; i < elements; ++i) {
    out.fulcrums.push_back(walker.point(s[i]));
    out.tangents.push_back(walker.tangent(s[i]));
  }
  return out;
}

std::vector<double> walk_links(const PathWalker& walker, const std::vector<double>& pitch_chords,
                               int pitches, double start) {
  const int L = static_cast<int>(pitch_chords.size());
  std::vector<double> s(static_cast<std::size_t>(pitches) * L + 1, start);
  for (int k = 0; k < pitches * L; ++k) s[k + 1] = next_point(walker, s[k], pitch_chords[k % L]);
  return s;
}

double link_closure_error(const std::vector<PathCircle>& circles,
                          const std::vector<double>& pitch_chords, int pitches, double start) {
  const PathWalker walker(circles);
  return walk_links(walker, pitch_chords, pitches, start).back() - start - walker.length();
}

ChainPlacement place_links(const std::vector<PathCircle>& circles,
                           const std::vector<double>& pitch_chords, int pitches, double start) {
  BELTCORE_DEMAND(pitches > 2 && !pitch_chords.empty(), "place_links arguments");
  const PathWalker walker(circles);
  const std::vector<double> s = walk_links(walker, pitch_chords, pitches, start);
  ChainPlacement out;
  for (double c : pitch_chords) out.chords.span += c;
  out.chords.wrap.assign(circles.size(), 0.0);
  out.circles = circles;
  for (std::size_t k = 0; k + 1 < s.size(); ++k) {
    out.fulcrums.push_back(walker.point(s[k]));
    out.tangents.push_back(walker.tangent(s[k]));
  }
  return out;
}

}  // namespace beltcore
