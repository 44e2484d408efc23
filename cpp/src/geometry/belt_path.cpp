#include "beltcore/geometry/belt_path.hpp"

#include <cmath>
#include <string>

#include "beltcore/common/error.hpp"

namespace beltcore {

NoTangentError::NoTangentError(int from_, int to_, double distance_, double delta_)
    : std::runtime_error("no common tangent between circles " + std::to_string(from_) + " and " +
                         std::to_string(to_)),
      from(from_),
      to(to_),
      distance(distance_),
      delta(delta_) {}

namespace {
// Turn from direction a to direction b, counter-clockwise, in [0, 2 pi).
double ccw_turn(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  double angle = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
  if (angle < 0.0) angle += 2.0 * M_PI;
  return angle >= 2.0 * M_PI ? 0.0 : angle;
}
}  // namespace

BeltPath compute_belt_path(const std::vector<PathCircle>& circles) {
  const int n = static_cast<int>(circles.size());
  BELTCORE_DEMAND(n >= 2, "a path needs at least two circles");
  BeltPath path;
  path.spans.resize(n);
  path.wrap.resize(n);

  // Free spans: common tangents of consecutive circles.
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const PathCircle& a = circles[i];
    const PathCircle& b = circles[j];
    BELTCORE_DEMAND(a.radius > 0.0 && (a.sense == 1 || a.sense == -1), "bad circle");
    const Eigen::Vector2d d = b.center - a.center;
    const double distance2 = d.squaredNorm();
    const double delta = b.sense * b.radius - a.sense * a.radius;
    if (distance2 <= delta * delta) throw NoTangentError(i, j, std::sqrt(distance2), delta);
    const double length = std::sqrt(distance2 - delta * delta);
    const Eigen::Vector2d t = (length * d - delta * rot90(d)) / distance2;
    const Eigen::Vector2d normal(t.y(), -t.x());  // rot -90: from centre to tangent point, s=+1
    PathSpan& span = path.spans[i];
    span.from = i;
    span.to = j;
    span.direction = t;
    span.length = length;
    span.start = a.center + a.sense * a.radius * normal;
    span.end = b.center + b.sense * b.radius * normal;
  }

  // Wrap arcs: the turn from the incoming to the outgoing span, in the circle's sense.
  path.length = 0.0;
  path.signed_wrap_sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& in = path.spans[(i + n - 1) % n].direction;
    const Eigen::Vector2d& out = path.spans[i].direction;
    const double turn = circles[i].sense > 0 ? ccw_turn(in, out) : ccw_turn(out, in);
    path.wrap[i] = turn;
    path.signed_wrap_sum += circles[i].sense * turn;
    path.length += path.spans[i].length + circles[i].radius * turn;
  }
  return path;
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 == 0.0) return (p - a).norm();
  const double s = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return (p - (a + s * ab)).norm();
}

}  // namespace beltcore
