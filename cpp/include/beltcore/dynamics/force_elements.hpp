#pragma once
/// The general force elements a multibody system is built from beside the tooth contacts
/// (tooth_contact.hpp): a point spring-damper (the cord), a rotary spring-damper (bending)
/// and an applied torque (drives and loads).

#include <Eigen/Core>
#include <functional>

#include "beltcore/dynamics/multibody.hpp"

namespace beltcore {

/// Isotropic zero-length spring-damper between a point of body a and a point of body b
/// (local coordinates, m). With b = -1 the second point is fixed at `ground` (global, m).
/// Force on a: k d + c d', d = p_b - p_a (and the opposite on b).
class PointSpringDamper : public ForceElementT<PointSpringDamper> {
 public:
  PointSpringDamper(int body_a, Eigen::Vector2d local_a, int body_b, Eigen::Vector2d local_b,
                    double stiffness_n_per_m, double damping_n_s_per_m,
                    Eigen::Vector2d ground = Eigen::Vector2d::Zero());
  template <typename S>
  void compute(double t, const S* z, S* f) const;
  double potential_energy(const double* z) const override;
  double dissipated_power(double t, const double* z) const override;

 private:
  Eigen::Vector2d local_a_, local_b_, ground_;
  double k_, c_;
};

/// Rotational spring-damper between bodies a and b: torque on a
/// k (theta_b - theta_a - rest) + c (omega_b - omega_a), the opposite on b.
class RotarySpringDamper : public ForceElementT<RotarySpringDamper> {
 public:
  RotarySpringDamper(int body_a, int body_b, double stiffness_n_m_per_rad,
                     double damping_n_m_s_per_rad, double rest_angle_rad);
  template <typename S>
  void compute(double t, const S* z, S* f) const;
  double potential_energy(const double* z) const override;
  double dissipated_power(double t, const double* z) const override;
  /// Torques on the two angles from the angles and speeds.
  unsigned jacobian_outputs() const override { return 1u << 2 | 1u << 5; }
  unsigned jacobian_inputs() const override { return 1u << 2 | 1u << 5 | 1u << 8 | 1u << 11; }

 private:
  double k_, c_, rest_;
};

/// A torque on body a given by a function of time and of the body's angle and speed
/// (drive or load torques with harmonics of the body's own rotation). N m.
class AppliedTorque : public ForceElementT<AppliedTorque> {
 public:
  /// torque(t, angle, speed) with its derivatives d/dangle and d/dspeed.
  struct Law {
    std::function<double(double, double, double)> value;
    std::function<double(double, double, double)> d_angle;
    std::function<double(double, double, double)> d_speed;
  };
  AppliedTorque(int body, Law law);
  template <typename S>
  void compute(double t, const S* z, S* f) const;
  /// A torque on the body's angle from its angle and speed.
  unsigned jacobian_outputs() const override { return 1u << 2; }
  unsigned jacobian_inputs() const override { return 1u << 2 | 1u << 5; }

 private:
  Law law_;
};

}  // namespace beltcore
