#pragma once
/// Initial placement of the tooth chain on the static belt path.
///
/// N rigid elements joined at fulcrums form a closed polygon: consecutive fulcrums are
/// one chord c = pitch + joint gap apart and all lie on a path through "fulcrum
/// circles", one per pulley (chain_geometry): on a toothed pulley wrapped by the teeth
/// near the chain pitch circle p / (2 sin(pi/z)) (docs/model.md, "Pulleys' geometry": a
/// rigid-link chain sits at R (pi/z) / sin(pi/z)), elsewhere near the circle whose polygon
/// wraps as much as the pitch-line circle, each where the contacts carry the chain at the
/// placement's tension.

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

/// Fulcrum-to-fulcrum distances: on spans, and on the arc of each circle (0: as on spans).
/// A wrapped joint bends by the chord angle, so its gap vector is shorter than the
/// elements' axial gaps by cos(psi): wrapped chords are longer for the same tension.
struct Chords {
  double span = 0.0;
  std::vector<double> wrap;  ///< (circles)
};

/// Arc lengths of elements + 1 points from s = start (m, 0 to one chord: the chain's phase
/// on the path), each one chord after the previous (the wrap chord of a circle when both
/// points lie on its arc, else the span chord).
std::vector<double> walk_chords(const PathWalker& walker, const Chords& chords, int elements,
                                double start = 0.0);

/// Closure error of the polygon started at `start`: arc length reached after `elements`
/// chords minus start and the path length, m (0 when the chain closes).
double closure_error(const std::vector<PathCircle>& fulcrum_circles, const Chords& chords,
                     int elements, double start = 0.0);

/// Chain pitch circle radius c / (2 sin(pi/z)).
double chain_pitch_radius(double chord, int teeth);

/// The placed chain.
struct ChainPlacement {
  std::vector<Eigen::Vector2d> fulcrums;  ///< (N) rear fulcrum of each element, m
  std::vector<Eigen::Vector2d> tangents;  ///< (N) unit path tangent at each fulcrum
  Chords chords;                          ///< fulcrum-to-fulcrum distances
  std::vector<PathCircle> circles;        ///< (pulleys) the fulcrum circles used
};

/// Places the fulcrums of `elements` chords on the path through `fulcrum_circles`,
/// the first `start` (m) along it from its start on circle 0. The chord should close the
/// chain.
ChainPlacement place_chain(const std::vector<PathCircle>& fulcrum_circles, const Chords& chords,
                           int elements, double start = 0.0);

/// A chain of links whose chords (m, rear point to the next link's rear point) repeat
/// `pitch_chords` (one pitch, in the running direction) `pitches` times: the arc lengths of
/// its pitches x pitch_chords.size() + 1 points from s = start, each one chord after the
/// last.
std::vector<double> walk_links(const PathWalker& walker, const std::vector<double>& pitch_chords,
                               int pitches, double start = 0.0);

/// Closure error of that chain on the path through `circles`, m (0 when it closes).
double link_closure_error(const std::vector<PathCircle>& circles,
                          const std::vector<double>& pitch_chords, int pitches, double start = 0.0);

/// Places the rear points of that chain's links (fulcrums, pitches x pitch_chords.size())
/// on the path through `circles`, the first `start` (m) along it from its start on circle 0.
/// The placement's chords carry the pitch chord (the sum of pitch_chords) on spans and
/// wraps alike.
ChainPlacement place_links(const std::vector<PathCircle>& circles,
                           const std::vector<double>& pitch_chords, int pitches,
                           double start = 0.0);

}  // namespace beltcore
