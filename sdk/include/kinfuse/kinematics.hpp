// Rigid-body kinematics of the method (paper eqs 1, 2, 7-11, 13) and the project's joint-angle
// convention (docs/conventions.md), as small inline functions shared by the engine, the filters
// and the simulator. All are pure functions of their arguments: no state, no allocation.
#pragma once

#include <algorithm>
#include <cmath>

#include "kinfuse/types.hpp"

namespace kinfuse {

/// v rotated by q: q v q* (eqs 3-5, 9).
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  return q * v;
}
/// v rotated by q*: q* v q (eqs 7, 11, 14).
inline Vec3 rotate_inverse(const Quat& q, const Vec3& v) {
  return q.conjugate() * v;
}

/// Eq 1: acceleration of point B from that of point A on the same rigid body,
/// a_B = a_A + w x (w x r_AB) + w_dot x r_AB (all in one frame).
inline Vec3 transfer_acceleration(const Vec3& a_A, const Vec3& omega, const Vec3& omega_dot,
                                  const Vec3& r_AB) {
  return a_A + omega.cross(omega.cross(r_AB)) + omega_dot.cross(r_AB);
}

/// Eq 2: the accelerometer model, S_a = S_a1 + w x (w x r1) + w_dot x r1 - S_g, with
/// S_g = q* g_E q (eq 7) and S_a1 = q* E_a1 q (eq 11).
inline Vec3 accelerometer_model(const Quat& q, const Vec3& a1_earth, const Vec3& omega,
                                const Vec3& omega_dot, const Vec3& r1) {
  return transfer_acceleration(rotate_inverse(q, a1_earth - gravity_earth()), omega, omega_dot, r1);
}

/// Eqs 8-9: acceleration of the exit joint centre in the Earth frame, from the segment's
/// specific force S_a, E_a2 = q (S_a + w x (w x r2) + w_dot x r2 + S_g) q*.
inline Vec3 exit_acceleration_earth(const Quat& q, const Vec3& specific_force, const Vec3& omega,
                                    const Vec3& omega_dot, const Vec3& r2) {
  return rotate(q, transfer_acceleration(specific_force, omega, omega_dot, r2)) + gravity_earth();
}

/// Eq 13: the initial orientation from a still accelerometer mean a0 and field mean B0 (segment
/// frame): Earth Y along a0, Z along B0 x a0, X = Y x Z. Returns segment-to-Earth E_q(0), whose
/// rotation matrix has the Earth axes x, y, z (in segment coordinates) as its rows:
/// rotate(q, a0) is +Y |a0| and rotate(q, B0) lies in the Earth X-Y plane with X > 0.
/// Requires a0 and B0 finite and not parallel.
inline Quat startup_orientation(const Vec3& a0, const Vec3& B0) {
  const Vec3 y = a0.normalized();
  const Vec3 z = B0.cross(a0).normalized();
  const Vec3 x = y.cross(z);
  // Row i of R_ES is Earth axis i written in segment coordinates, so R_ES v_S = [x.v, y.v, z.v]
  // are the Earth coordinates of v: this matrix already maps segment to Earth (no transpose;
  // its transpose, with the Earth axes as columns, is R_SE).
  Mat3 R_ES;
  R_ES.row(0) = x.transpose();
  R_ES.row(1) = y.transpose();
  R_ES.row(2) = z.transpose();
  return Quat(R_ES).normalized();
}

/// Like startup_orientation() without a field (filters without magnetometer): Earth X is the
/// segment's X axis projected onto the horizontal plane (its Z axis where X is near vertical).
inline Quat startup_orientation_gravity_only(const Vec3& a0) {
  const Vec3 y = a0.normalized();
  Vec3 x = Vec3::UnitX() - Vec3::UnitX().dot(y) * y;
  if (x.norm() < 0.1) x = Vec3::UnitZ() - Vec3::UnitZ().dot(y) * y;
  x.normalize();
  const Vec3 z = x.cross(y);
  Mat3 R_ES;
  R_ES.row(0) = x.transpose();
  R_ES.row(1) = y.transpose();
  R_ES.row(2) = z.transpose();
  return Quat(R_ES).normalized();
}

/// Cardan Z-X-Y angles (rad) of a relative rotation R = Rz(a) Rx(b) Ry(c): returns [a, b, c].
inline Vec3 cardan_zxy(const Mat3& R) {
  const double b = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  const double a = std::atan2(-R(0, 1), R(1, 1));
  const double c = std::atan2(-R(2, 0), R(2, 2));
  return Vec3(a, b, c);
}

/// The rotation Rz(a) Rx(b) Ry(c) of Cardan Z-X-Y angles [a, b, c] (rad).
inline Mat3 from_cardan_zxy(const Vec3& abc) {
  return (Eigen::AngleAxisd(abc.x(), Vec3::UnitZ()) * Eigen::AngleAxisd(abc.y(), Vec3::UnitX()) *
          Eigen::AngleAxisd(abc.z(), Vec3::UnitY()))
      .toRotationMatrix();
}

/// Signs that turn Cardan Z-X-Y angles of R_rel = R_prox^T R_dist into clinical angles
/// (flexion, adduction, internal rotation), for segment frames with X anterior, Y superior,
/// Z to the right on both sides.
struct ClinicalSigns {
  double flexion = 1.0;    ///< +1 for hip and ankle (dorsiflexion +), -1 for the knee
  double adduction = 1.0;  ///< +1 on the right, -1 on the left
  double rotation = 1.0;   ///< +1 on the right (internal +), -1 on the left
};

/// Joint angles in clinical signs (rad): [flexion, adduction, rotation] of the distal segment
/// relative to the proximal one (docs/conventions.md, "Joint angles").
inline Vec3 clinical_joint_angles(const Quat& q_prox, const Quat& q_dist,
                                  const ClinicalSigns& signs) {
  const Mat3 R_rel = (q_prox.conjugate() * q_dist).toRotationMatrix();
  const Vec3 zxy = cardan_zxy(R_rel);
  return Vec3(signs.flexion * zxy.x(), signs.adduction * zxy.y(), signs.rotation * zxy.z());
}

/// Angle of the rotation between two orientations, rad, in [0, pi].
inline double angle_between(const Quat& a, const Quat& b) {
  const double w = std::abs((a.conjugate() * b).normalized().w());
  return 2.0 * std::acos(std::min(1.0, w));
}

}  // namespace kinfuse
