// Pieces shared by the Filter plugins: quaternion algebra on 4-vectors (w x y z, the paper's
// order), the rotation Jacobians of eqs 7, 11 and 14, the exponential map, the numerical
// differentiator that turns the gyroscope into the omega_dot measurement of eq 18, input checks
// and the start-up of eqs 12-13.
#pragma once

#include <cmath>
#include <cstdint>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse::filters {

using Vec4 = Eigen::Matrix<double, 4, 1>;   ///< a quaternion as [w, x, y, z]
using Mat4 = Eigen::Matrix<double, 4, 4>;   ///< a quaternion product matrix
using Mat34 = Eigen::Matrix<double, 3, 4>;  ///< d(3-vector)/d(quaternion)
using Mat43 = Eigen::Matrix<double, 4, 3>;  ///< d(quaternion)/d(3-vector)

/// The quaternion as the 4-vector [w, x, y, z].
inline Vec4 to_vec4(const Quat& q) {
  return Vec4(q.w(), q.x(), q.y(), q.z());
}
/// The 4-vector [w, x, y, z] as an Eigen quaternion (not normalised).
inline Quat to_quat(const Vec4& v) {
  return Quat(v[0], v[1], v[2], v[3]);
}

/// L(p) with p ⊗ q = L(p) q (Hamilton product, w x y z).
inline Mat4 left_matrix(const Vec4& p) {
  Mat4 m;
  m << p[0], -p[1], -p[2], -p[3],  //
      p[1], p[0], -p[3], p[2],     //
      p[2], p[3], p[0], -p[1],     //
      p[3], -p[2], p[1], p[0];
  return m;
}

/// R(p) with q ⊗ p = R(p) q (Hamilton product, w x y z).
inline Mat4 right_matrix(const Vec4& p) {
  Mat4 m;
  m << p[0], -p[1], -p[2], -p[3],  //
      p[1], p[0], p[3], -p[2],     //
      p[2], -p[3], p[0], p[1],     //
      p[3], p[2], -p[1], p[0];
  return m;
}

/// R([0, v]) for a pure quaternion [0, v]: q ⊗ [0, v] = right_matrix_pure(v) q.
inline Mat4 right_matrix_pure(const Vec3& v) {
  return right_matrix(Vec4(0.0, v[0], v[1], v[2]));
}

/// The last three columns of L(q): q ⊗ [0, v] = left_matrix_vec(q) v.
inline Mat43 left_matrix_vec(const Vec4& q) {
  Mat43 m;
  m << -q[1], -q[2], -q[3],  //
      q[0], -q[3], q[2],     //
      q[3], q[0], -q[1],     //
      -q[2], q[1], q[0];
  return m;
}

/// [v]x, the cross-product matrix: v x u = skew(v) u.
inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v[2], v[1],  //
      v[2], 0.0, -v[0],   //
      -v[1], v[0], 0.0;
  return m;
}

/// q* ⊗ [0, v] ⊗ q as a polynomial in the (not necessarily unit) q (eqs 7, 11, 14).
inline Vec3 rotate_inverse_poly(const Vec4& q, const Vec3& v) {
  const double w = q[0];
  const Vec3 e = q.tail<3>();
  return (w * w - e.squaredNorm()) * v + 2.0 * e.dot(v) * e - 2.0 * w * e.cross(v);
}

/// d/dq of rotate_inverse_poly(q, v) (3x4, columns w x y z).
inline Mat34 rotate_inverse_poly_jacobian(const Vec4& q, const Vec3& v) {
  const double w = q[0];
  const Vec3 e = q.tail<3>();
  Mat34 j;
  j.col(0) = 2.0 * w * v - 2.0 * e.cross(v);
  j.rightCols<3>() = -2.0 * v * e.transpose() + 2.0 * e.dot(v) * Mat3::Identity() +
                     2.0 * e * v.transpose() + 2.0 * w * skew(v);
  return j;
}

/// S_v = q̂* ⊗ [0, E_v] ⊗ q̂ with q̂ = q/|q| (a rotation: carries no information on |q|), and its
/// Jacobian with respect to the un-normalised q, written into *jac when jac is not null.
inline Vec3 rotate_inverse_normalised(const Vec4& q, const Vec3& v, Mat34* jac) {
  const double n = q.norm();
  const Vec4 qn = q / n;
  const Vec3 u = rotate_inverse_poly(qn, v);
  if (jac != nullptr) {
    // d(qn)/dq = (I - qn qn^T)/|q|; d(poly)/d(qn) at unit qn along qn is 2u.
    *jac = (rotate_inverse_poly_jacobian(qn, v) - 2.0 * u * qn.transpose()) / n;
  }
  return u;
}

/// d/dw of w x (w x r) = (w.r) I + w r^T - 2 r w^T (eq 2, centripetal term).
inline Mat3 centripetal_jacobian(const Vec3& omega, const Vec3& r) {
  return omega.dot(r) * Mat3::Identity() + omega * r.transpose() - 2.0 * r * omega.transpose();
}

/// The kinematic part of eq 2: w x (w x r1) + w_dot x r1.
inline Vec3 lever_arm_acceleration(const Vec3& omega, const Vec3& omega_dot, const Vec3& r) {
  return omega.cross(omega.cross(r)) + omega_dot.cross(r);
}

/// exp of a rotation vector theta (rad): the unit quaternion of angle |theta| about theta.
inline Quat quat_exp(const Vec3& theta) {
  const double a = theta.norm();
  if (a < 1e-8) {
    // Second-order series: accurate to 1e-24 here.
    return Quat(1.0 - a * a / 8.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  }
  const double s = std::sin(0.5 * a) / a;
  return Quat(std::cos(0.5 * a), s * theta.x(), s * theta.y(), s * theta.z());
}

/// log of a unit quaternion: its rotation vector (rad), angle in [0, pi].
inline Vec3 quat_log(const Quat& q_in) {
  const Quat q = q_in.w() < 0.0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return 2.0 * std::atan2(s, q.w()) / s * v;
}

/// The right Jacobian of SO(3): exp(phi + d) ≈ exp(phi) exp(Jr(phi) d).
inline Mat3 right_jacobian_so3(const Vec3& phi) {
  const double a = phi.norm();
  const Mat3 k = skew(phi);
  if (a < 1e-5) return Mat3::Identity() - 0.5 * k + k * k / 6.0;
  const double a2 = a * a;
  return Mat3::Identity() - (1.0 - std::cos(a)) / a2 * k + (a - std::sin(a)) / (a2 * a) * k * k;
}

/// The angular-acceleration measurement of eq 18, from the gyroscope by the second-order
/// backward difference (derivative at t_k of the parabola through the last three valid samples,
/// over the actual, possibly unequal, time steps; exact for quadratic rates, so no half-step lag
/// as a two-point difference has). With only two consecutive valid samples it falls back to the
/// two-point difference; a missing sample restarts it. noise_gain2() is the sum of the squared
/// coefficients: the measurement's variance is gyro_noise^2 * noise_gain2() for white gyro noise.
class RateDifferentiator {
 public:
  /// Forgets the history (start-up, or after a missing gyroscope sample).
  void reset() { count_ = 0; }

  /// Feeds one sample w_k taken dt after the previous one. Returns true and sets *omega_dot when
  /// an estimate exists.
  bool update(const Vec3& omega, double dt, Vec3* omega_dot) {
    if (count_ >= 2) {
      const double h1 = dt;
      const double h2 = dt_prev_;
      const double c0 = (2.0 * h1 + h2) / (h1 * (h1 + h2));
      const double c1 = -(h1 + h2) / (h1 * h2);
      const double c2 = h1 / (h2 * (h1 + h2));
      *omega_dot = c0 * omega + c1 * w1_ + c2 * w2_;
      gain2_ = c0 * c0 + c1 * c1 + c2 * c2;
    } else if (count_ == 1) {
      *omega_dot = (omega - w1_) / dt;
      gain2_ = 2.0 / (dt * dt);
    }
    const bool ok = count_ >= 1;
    w2_ = w1_;
    w1_ = omega;
    dt_prev_ = dt;
    if (count_ < 2) ++count_;
    return ok;
  }

  /// Sum of the squared difference coefficients of the last estimate, 1/s^2.
  double noise_gain2() const { return gain2_; }

 private:
  Vec3 w1_ = Vec3::Zero();  // w_{k-1}
  Vec3 w2_ = Vec3::Zero();  // w_{k-2}
  double dt_prev_ = 0.0;    // t_{k-1} - t_{k-2}
  double gain2_ = 0.0;
  int count_ = 0;
};

/// Which parts of one FilterInput are usable (finite), as FilterFlags.
struct InputValidity {
  bool dt_ok = false;   ///< dt positive and finite
  bool gyr_ok = false;  ///< gyroscope sample finite
  bool acc_ok = false;  ///< accelerometer sample, a1 and r1 finite
  bool mag_ok = false;  ///< magnetometer sample finite and non-zero
  FilterFlags flags;    ///< kBadTimeStep / kGyrMissing / kAccMissing / kMagMissing
};

/// Checks one input; `want_mag` false marks the magnetometer as not used (kMagMissing not set).
InputValidity check_input(const FilterInput& in, bool want_mag);

/// What start-up (eqs 12-13) yields.
struct Startup {
  Quat q0 = Quat::Identity();                      ///< E_q(0), segment to Earth
  Vec3 field_earth{kMissing, kMissing, kMissing};  ///< E_B (eq 12), NaN when not used
  double field_norm = kMissing;   ///< |S_B(0)|, the reference of the field-norm gate
  Vec3 gyro_bias = Vec3::Zero();  ///< still-period mean rate (subtracted when enabled)
};

/// Eqs 12-13 from the still period: E_q(0) is still.q0 when set, otherwise eq 13 (gravity-only
/// variant when the magnetometer is not used or its mean is missing); E_B = q(0) S_B(0) q(0)*.
/// Throws DataError naming `owner` when the accelerometer mean is not finite and non-zero, or
/// when the field mean is parallel to it.
Startup run_startup(const StillPeriod& still, bool use_magnetometer, bool use_gyro_bias,
                    const char* owner);

/// The declaration of `use_startup_bias` (whether run_startup's still-period gyro mean is
/// subtracted from S_w), shared by every filter.
ParamSpec startup_bias_param();
/// The declaration of `mag_norm_gate` (|S_B|/|S_B(0)| - 1 above which a magnetometer sample is
/// rejected; 0 = off), shared by every filter that reads the magnetometer.
ParamSpec mag_norm_gate_param();
/// The declaration of `acc_gate` of the EKFs (|z_a - h_a| above which an accelerometer sample is
/// rejected as an impact, m/s^2; 0 = off).
ParamSpec ekf_acc_gate_param();

/// Swing-twist decomposition: the signed rotation angle (rad) of q about the unit axis `axis`.
double twist_angle(const Quat& q, const Vec3& axis);

}  // namespace kinfuse::filters
