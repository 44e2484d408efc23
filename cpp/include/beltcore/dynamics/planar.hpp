#pragma once
/// Planar rigid-body kinematics, templated on the scalar so that the same code gives
/// values (double) and exact derivatives (Eigen::AutoDiffScalar). Math utilities: they
/// take coordinates, not the model.
///
/// A body's coordinates are q = (x, y, theta): the position of its reference point (its
/// centre of mass) and the rotation of its frame; its velocities u = (vx, vy, omega).

#include <cmath>

namespace beltcore::planar {

/// A 2-vector of any scalar.
template <typename S>
struct Vec {
  S x;
  S y;
};

template <typename S>
Vec<S> operator+(const Vec<S>& a, const Vec<S>& b) {
  return {a.x + b.x, a.y + b.y};
}
template <typename S>
Vec<S> operator-(const Vec<S>& a, const Vec<S>& b) {
  return {a.x - b.x, a.y - b.y};
}
template <typename S>
Vec<S> operator*(const S& s, const Vec<S>& a) {
  return {s * a.x, s * a.y};
}
template <typename S>
S dot(const Vec<S>& a, const Vec<S>& b) {
  return a.x * b.x + a.y * b.y;
}
/// z-component of a x b.
template <typename S>
S cross(const Vec<S>& a, const Vec<S>& b) {
  return a.x * b.y - a.y * b.x;
}
/// a rotated by +90 degrees.
template <typename S>
Vec<S> perp(const Vec<S>& a) {
  return {-a.y, a.x};
}

/// The cosine and sine of a body's rotation, computed once for all its points.
template <typename S>
struct Rotation {
  S c;
  S s;
};

template <typename S>
Rotation<S> rotation(const S& theta) {
  using std::cos;
  using std::sin;
  return {cos(theta), sin(theta)};
}

/// Largest angle step of turned_by: below it the series' first term left out is under
/// 1e-22 of sin d and cos d.
inline constexpr double kTurnSeriesAngle = 1.0 / 64.0;

/// The rotation r0 turned further by the angle d, |d| <= kTurnSeriesAngle, without the
/// math library: sin d and cos d by their series to d^9 and d^8, so the result is
/// cos(theta0 + d), sin(theta0 + d) within the rounding of the last products (an ulp or
/// two of 1) when r0 is the rotation of theta0.
inline Rotation<double> turned_by(const Rotation<double>& r0, double d) {
  const double d2 = d * d;
  const double s =
      d *
      (1.0 - d2 * (1.0 / 6.0) *
                 (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0) * (1.0 - d2 * (1.0 / 72.0)))));
  const double c =
      1.0 -
      d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
  return {r0.c * c - r0.s * s, r0.s * c + r0.c * s};
}

/// Body-fixed vector (local, in the body frame) rotated into the global frame.
template <typename S>
Vec<S> rotate(const Rotation<S>& r, double local_x, double local_y) {
  return {r.c * local_x - r.s * local_y, r.s * local_x + r.c * local_y};
}

template <typename S>
Vec<S> rotate(const S& theta, double local_x, double local_y) {
  return rotate(rotation(theta), local_x, local_y);
}

/// Position and velocity of a body-fixed point.
template <typename S>
struct PointMotion {
  Vec<S> position;  ///< global, m
  Vec<S> velocity;  ///< global, m/s
  Vec<S> arm;       ///< from the body reference point to the point, global, m
};

/// Motion of the body point with local coordinates (lx, ly), for coordinates q and
/// velocities u (each 3 long), with the body's rotation r = rotation(q[2]).
template <typename S>
PointMotion<S> point_motion(const S* q, const S* u, const Rotation<S>& r, double lx, double ly) {
  PointMotion<S> m;
  m.arm = rotate(r, lx, ly);
  m.position = {q[0] + m.arm.x, q[1] + m.arm.y};
  const Vec<S> swirl = perp(m.arm);
  m.velocity = {u[0] + u[2] * swirl.x, u[1] + u[2] * swirl.y};
  return m;
}

/// The same computing the rotation.
template <typename S>
PointMotion<S> point_motion(const S* q, const S* u, double lx, double ly) {
  return point_motion(q, u, rotation(q[2]), lx, ly);
}

}  // namespace beltcore::planar
