#include "beltcore/dynamics/force_elements.hpp"

#include <type_traits>

#include "beltcore/common/error.hpp"
#include "beltcore/dynamics/planar.hpp"

namespace beltcore {

// ---------------------------------------------------------------------------------------
// Point spring-damper

PointSpringDamper::PointSpringDamper(int body_a, Eigen::Vector2d local_a, int body_b,
                                     Eigen::Vector2d local_b, double stiffness_n_per_m,
                                     double damping_n_s_per_m, Eigen::Vector2d ground)
    : ForceElementT(body_a, body_b),
      local_a_(local_a),
      local_b_(local_b),
      ground_(ground),
      k_(stiffness_n_per_m),
      c_(damping_n_s_per_m) {}

template <typename S>
void PointSpringDamper::compute(double /*t*/, const S* z, S* f) const {
  using planar::Vec;
  const auto a = planar::point_motion(z, z + 3, input_rotation(z, 0), local_a_.x(), local_a_.y());
  Vec<S> pb{S(ground_.x()), S(ground_.y())};
  Vec<S> vb{S(0.0), S(0.0)};
  planar::PointMotion<S> b;
  if (body_b() >= 0) {
    b = planar::point_motion(z + 6, z + 9, input_rotation(z, 1), local_b_.x(), local_b_.y());
    pb = b.position;
    vb = b.velocity;
  }
  const Vec<S> d = pb - a.position;
  const Vec<S> dd = vb - a.velocity;
  const Vec<S> force{k_ * d.x + c_ * dd.x, k_ * d.y + c_ * dd.y};  // on a
  f[0] = force.x;
  f[1] = force.y;
  f[2] = planar::cross(a.arm, force);
  if (body_b() >= 0) {
    f[3] = -force.x;
    f[4] = -force.y;
    f[5] = -planar::cross(b.arm, force);
  } else {
    f[3] = f[4] = f[5] = S(0.0);
  }
}

double PointSpringDamper::potential_energy(const double* z) const {
  const auto a = planar::point_motion(z, z + 3, input_rotation(z, 0), local_a_.x(), local_a_.y());
  planar::Vec<double> pb{ground_.x(), ground_.y()};
  if (body_b() >= 0) {
    pb = planar::point_motion(z + 6, z + 9, input_rotation(z, 1), local_b_.x(), local_b_.y())
             .position;
  }
  const auto d = pb - a.position;
  return 0.5 * k_ * planar::dot(d, d);
}

double PointSpringDamper::dissipated_power(double /*t*/, const double* z) const {
  const auto a = planar::point_motion(z, z + 3, input_rotation(z, 0), local_a_.x(), local_a_.y());
  planar::Vec<double> vb{0.0, 0.0};
  if (body_b() >= 0) {
    vb = planar::point_motion(z + 6, z + 9, input_rotation(z, 1), local_b_.x(), local_b_.y())
             .velocity;
  }
  const auto dd = vb - a.velocity;
  return c_ * planar::dot(dd, dd);
}

// ---------------------------------------------------------------------------------------
// Rotary spring-damper

RotarySpringDamper::RotarySpringDamper(int body_a, int body_b, double stiffness_n_m_per_rad,
                                       double damping_n_m_s_per_rad, double rest_angle_rad)
    : ForceElementT(body_a, body_b),
      k_(stiffness_n_m_per_rad),
      c_(damping_n_m_s_per_rad),
      rest_(rest_angle_rad) {
  BELTCORE_DEMAND(body_b >= 0, "a rotary spring joins two bodies");
}

template <typename S>
void RotarySpringDamper::compute(double /*t*/, const S* z, S* f) const {
  const S torque = k_ * (z[8] - z[2] - rest_) + c_ * (z[11] - z[5]);  // on a
  f[0] = f[1] = f[3] = f[4] = S(0.0);
  f[2] = torque;
  f[5] = -torque;
}

double RotarySpringDamper::potential_energy(const double* z) const {
  const double twist = z[8] - z[2] - rest_;
  return 0.5 * k_ * twist * twist;
}

double RotarySpringDamper::dissipated_power(double /*t*/, const double* z) const {
  const double rate = z[11] - z[5];
  return c_ * rate * rate;
}

// ---------------------------------------------------------------------------------------
// Applied torque

AppliedTorque::AppliedTorque(int body, Law law) : ForceElementT(body, -1), law_(std::move(law)) {}

template <typename S>
void AppliedTorque::compute(double t, const S* z, S* f) const {
  f[0] = f[1] = f[3] = f[4] = f[5] = S(0.0);
  if constexpr (std::is_same_v<S, double>) {
    f[2] = law_.value(t, z[2], z[5]);
  } else {
    // Value and the chain rule through the body's angle and speed.
    const double value = law_.value(t, z[2].value(), z[5].value());
    f[2] = S(value, law_.d_angle(t, z[2].value(), z[5].value()) * z[2].derivatives() +
                        law_.d_speed(t, z[2].value(), z[5].value()) * z[5].derivatives());
  }
}

// Both scalar types are used through the virtual overloads; instantiate them here.
template void AppliedTorque::compute<double>(double, const double*, double*) const;
template void AppliedTorque::compute<ElementAd>(double, const ElementAd*, ElementAd*) const;
template void PointSpringDamper::compute<double>(double, const double*, double*) const;
template void PointSpringDamper::compute<ElementAd>(double, const ElementAd*, ElementAd*) const;
template void RotarySpringDamper::compute<double>(double, const double*, double*) const;
template void RotarySpringDamper::compute<ElementAd>(double, const ElementAd*, ElementAd*) const;

}  // namespace beltcore
