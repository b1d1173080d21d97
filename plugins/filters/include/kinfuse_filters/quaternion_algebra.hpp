// Quaternion algebra on 4-vectors (w x y z, the paper's order) shared by the Filter plugins: the
// product matrices, the rotation polynomials and Jacobians of eqs 7, 11 and 14, the lever-arm
// acceleration of eq 2, the exponential and logarithm maps, the right Jacobian of SO(3) and the
// swing-twist angle.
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

/// q ⊗ [0, v] ⊗ q* (segment to Earth) as a polynomial in q: rotate_inverse_poly of the
/// conjugate [w, -x, -y, -z].
inline Vec3 rotate_poly(const Vec4& q, const Vec3& v) {
  return rotate_inverse_poly(Vec4(q[0], -q[1], -q[2], -q[3]), v);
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
  const double a2 = theta.squaredNorm();  // the series below need no square root
  if (a2 < 1e-16) {
    // Second-order series (a < 1e-8): accurate to 1e-24 here.
    return Quat(1.0 - a2 / 8.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  }
  if (a2 < 0.04) {
    // cos(h) and sin(h)/(2h), h = a/2 < 0.1, by their Taylor series in x = h^2 to x^6 and x^5:
    // the remainders are below 1e-22, so this is sin/cos to rounding, without the library call
    // (a step rotation w dt is almost always this small). Evaluated in Estrin's form (pairs of
    // terms combined with x^2 and x^4) rather than Horner's: half the chain of dependent
    // multiply-adds on the step's critical path (the next step needs this rotation).
    const double x = 0.25 * a2;
    const double x2 = x * x;
    const double x4 = x2 * x2;
    const double c = (1.0 - (1.0 / 2) * x) + x2 * (1.0 / 24 - (1.0 / 720) * x) +
                     x4 * ((1.0 / 40320 - (1.0 / 3628800) * x) + (1.0 / 479001600) * x2);
    const double s = 0.5 * ((1.0 - (1.0 / 6) * x) + x2 * (1.0 / 120 - (1.0 / 5040) * x) +
                            x4 * (1.0 / 362880 - (1.0 / 39916800) * x));
    return Quat(c, s * theta.x(), s * theta.y(), s * theta.z());
  }
  const double a = std::sqrt(a2);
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

/// The heading angle of eq 14's field direction (rad): the signed angle about Earth +Y from the
/// horizontal part of `m` (a field direction in the Earth frame) to that of `b` (the Earth field
/// direction E_B/|E_B|). *dpsi_dm (if not null) gets its derivative with respect to m. Returns
/// false (no usable heading) when either horizontal part is below 0.1 of its vector.
inline bool horizontal_angle(const Vec3& m, const Vec3& b, double* psi,
                             Eigen::Matrix<double, 1, 3>* dpsi_dm) {
  const double s = m.z() * b.x() - m.x() * b.z();  // (m x b) . Y
  const double c = m.x() * b.x() + m.z() * b.z();  // horizontal dot product
  const double mh2 = m.x() * m.x() + m.z() * m.z();
  const double bh2 = b.x() * b.x() + b.z() * b.z();
  if (mh2 < 0.01 * m.squaredNorm() || bh2 < 0.01 * b.squaredNorm()) return false;
  *psi = std::atan2(s, c);
  if (dpsi_dm != nullptr) {
    const double d = s * s + c * c;
    *dpsi_dm << (-c * b.z() - s * b.x()) / d, 0.0, (c * b.x() - s * b.z()) / d;
  }
  return true;
}

/// Swing-twist decomposition: the signed rotation angle (rad) of q about the unit axis `axis`.
inline double twist_angle(const Quat& q, const Vec3& axis) {
  const double p = q.vec().dot(axis);
  double a = 2.0 * std::atan2(p, q.w());
  if (a > M_PI) a -= 2.0 * M_PI;
  if (a < -M_PI) a += 2.0 * M_PI;
  return a;
}

}  // namespace kinfuse::filters
