#pragma once
/// Belt path over an ordered set of circles: tangent spans and wrap arcs.
///
/// Signed-radius method (docs/model.md, "Belt path"): each circle has
/// a pitch-line radius r > 0 and a sense s = +1 where the belt runs counter-clockwise
/// round it (its toothed face wraps it), s = -1 where it runs clockwise (its back wraps
/// it). For consecutive circles i, j with d = c_j - c_i, D = |d|, delta = s_j r_j - s_i r_i
/// the span has length L = sqrt(D^2 - delta^2) and direction
/// t = (L d - delta rot90(d)) / D^2; its tangent points are c + s r rotm90(t).
/// A math utility: it knows circles, not pulleys or the model spec.

#include <Eigen/Core>
#include <stdexcept>
#include <vector>

namespace beltcore {

/// One circle of the path: centre (m), pitch-line radius (m, > 0), sense (+1 or -1).
struct PathCircle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
  int sense = 1;
};

/// The free span leaving circle `from` for circle `to` (= from + 1, cyclically).
struct PathSpan {
  int from = 0;
  int to = 0;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();      ///< tangent point on `from`, m
  Eigen::Vector2d end = Eigen::Vector2d::Zero();        ///< tangent point on `to`, m
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();  ///< unit, the belt's running sense
  double length = 0.0;                                  ///< m
};

/// The closed path. Span i leaves circle i; wrap i is the arc on circle i.
struct BeltPath {
  std::vector<PathSpan> spans;   ///< (n), span i from circle i to circle i+1
  std::vector<double> wrap;      ///< (n) contact arc on each circle, rad, in [0, 2 pi)
  double length = 0.0;           ///< pitch-line length: spans + arcs, m
  double signed_wrap_sum = 0.0;  ///< sum of s_i wrap_i, rad; 2 pi for a closed simple path
};

/// No common tangent exists between circles `from` and `to` with the senses given
/// (centre distance D <= |delta|).
class NoTangentError : public std::runtime_error {
 public:
  NoTangentError(int from, int to, double distance, double delta);
  int from;
  int to;
  double distance;  ///< centre distance D, m
  double delta;     ///< s_j r_j - s_i r_i, m
};

/// Rotates a vector by +90 degrees.
inline Eigen::Vector2d rot90(const Eigen::Vector2d& v) { return {-v.y(), v.x()}; }

/// Computes the path over `circles` in running order (at least 2).
/// Throws NoTangentError when two consecutive circles have no common tangent.
BeltPath compute_belt_path(const std::vector<PathCircle>& circles);

/// Distance from point p to the segment [a, b], m.
double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b);

}  // namespace beltcore
