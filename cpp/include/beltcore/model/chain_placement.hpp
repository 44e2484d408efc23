#pragma once
/// Initial placement of the tooth chain on the static belt path.
///
/// N rigid elements joined at fulcrums form a closed polygon: consecutive fulcrums are
/// one chord c = pitch + joint gap apart and all lie on the path. On a toothed pulley
/// wrapped by the teeth the fulcrums lie on the chain pitch circle c / (2 sin(pi/z)), so
/// every element spans exactly one groove (2 pi / z; physics.md: the effective radius of
/// a rigid-link chain R (pi/z) / sin(pi/z)); elsewhere on the pitch-line circle of the
/// geometry stage. The chord is solved so that the polygon closes with N elements; the
/// joint gap c - pitch then sets the cord tension k (c - pitch).

#include <Eigen/Core>
#include <vector>

#include "beltcore/geometry/belt_path.hpp"

namespace beltcore {

/// A closed path through circles, walked by arc length.
class PathWalker {
 public:
  explicit PathWalker(std::vector<PathCircle> circles);
  double length() const { return path_.length; }
  /// Point at arc length s (wrapped into [0, length)).
  Eigen::Vector2d point(double s) const;
  /// Unit tangent (running direction) at arc length s.
  Eigen::Vector2d tangent(double s) const;
  /// Index of the circle whose arc contains s, or -1 on a span.
  int circle_at(double s) const;
  const BeltPath& path() const { return path_; }
  const std::vector<PathCircle>& circles() const { return circles_; }

 private:
  // Piece k: 2i = arc on circle i (from its arrival point), 2i + 1 = span i.
  int piece_at(double s, double* local) const;
  std::vector<PathCircle> circles_;
  BeltPath path_;
  std::vector<double> piece_start_;  // (2n + 1) arc length at each piece start
};

/// The placed chain.
struct ChainPlacement {
  std::vector<Eigen::Vector2d> fulcrums;  ///< (N) rear fulcrum of each element, m
  std::vector<Eigen::Vector2d> velocities;  ///< (N) fulcrum velocities at belt speed, m/s
  std::vector<double> arc_lengths;        ///< (N) path position of each fulcrum, m
  double chord_m = 0.0;                   ///< fulcrum-to-fulcrum distance
  std::vector<double> fulcrum_radii_m;    ///< (pulleys) radius of the fulcrum circles
};

/// Places `elements` fulcrums on the path through `circles` (pitch-line circles of the
/// geometry stage); `teeth[i]` > 0 marks a toothed pulley wrapped by the teeth, whose
/// circle becomes the chain pitch circle. `speed_m_per_s` gives the fulcrum velocities.
/// The first fulcrum sits where the belt leaves circle 0.
ChainPlacement place_chain(const std::vector<PathCircle>& circles, const std::vector<int>& teeth,
                           int elements, double pitch_m, double speed_m_per_s);

}  // namespace beltcore
