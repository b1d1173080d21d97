// An analytic motion of a serial chain of rigid segments, used as ground truth by the chain
// tests and by the oracle test filter.
//
// Segment k (k = 0..n-1) is entered at joint J_k and left at joint J_{k+1}; J_0 is the root's
// contact point, fixed at the Earth origin. Its orientation is
//   R_k(t) = R0_k * AngleAxis(th1_k(t), n1_k) * AngleAxis(th2_k(t), n2_k),  th_i(t) = A sin(w t +
//   p)
// with the body-frame angular velocity and acceleration in closed form:
//   w_S  = th2' n2 + th1' R2^T n1
//   w_S' = th2'' n2 + th1'' R2^T n1 - th2' th1' n2 x (R2^T n1).
// Joint and IMU positions follow from the lever arms (segment frame, from the IMU):
//   p_imu_k = p_J_k - R_k e_k,  p_J_{k+1} = p_imu_k + R_k x_k  (e_k: IMU -> entry, x_k: IMU ->
//   exit).
// Accelerations are taken by 4th-order central differences of positions (independent of eq 1).
#pragma once

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "kinfuse/kinematics.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse::test {

struct Angle {
  double amplitude, omega, phase;
  double value(double t) const { return amplitude * std::sin(omega * t + phase); }
  double rate(double t) const { return amplitude * omega * std::cos(omega * t + phase); }
  double accel(double t) const { return -amplitude * omega * omega * std::sin(omega * t + phase); }
};

struct SegmentMotion {
  Quat q0;
  Vec3 n1, n2;
  Angle th1, th2;
  Vec3 entry;  ///< IMU -> entry joint (segment frame), m
  Vec3 exit;   ///< IMU -> exit joint (segment frame), m
};

/// The chain motions of the tests: "two" (2 segments) and "three" (3 segments).
inline std::vector<SegmentMotion> chain_motion(int segments) {
  std::vector<SegmentMotion> m;
  m.push_back({Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, 0.1, 1).normalized())),
               Vec3::UnitZ(),
               Vec3(1, 0.3, 0).normalized(),
               {0.6, 2.1, 0.2},
               {0.3, 3.3, 1.0},
               Vec3(-0.03, -0.20, 0.02),
               Vec3(0.01, 0.22, -0.03)});
  m.push_back({Quat(Eigen::AngleAxisd(-0.5, Vec3(0.3, 1, 0.2).normalized())),
               Vec3(0.1, 0, 1).normalized(),
               Vec3::UnitX(),
               {0.9, 2.7, -0.4},
               {0.4, 4.1, 0.5},
               Vec3(0.02, 0.18, 0.01),
               Vec3(-0.04, -0.25, 0.02)});
  m.push_back({Quat(Eigen::AngleAxisd(0.8, Vec3(1, 0.2, 0.4).normalized())),
               Vec3(0, 1, 0.2).normalized(),
               Vec3(0.3, 0, 1).normalized(),
               {1.1, 3.5, 0.7},
               {0.5, 1.9, -0.2},
               Vec3(0.05, -0.15, 0.0),
               Vec3(0.0, 0.20, 0.03)});
  m.resize(static_cast<std::size_t>(segments));
  return m;
}

/// The analytic knee of the constraint tests: shank (segment 0, entered at the ankle) and thigh
/// (segment 1) joined at the knee, a hinge about segment Z in both frames. The thigh swings about
/// Z (amplitude `swing`), the knee flexes about the same axis (amplitude `flex`), both at 0.9 Hz;
/// the body faces 30 deg about Earth Y.
inline std::vector<SegmentMotion> knee_motion(double swing, double flex) {
  const Quat facing(Eigen::AngleAxisd(30.0 * M_PI / 180.0, Vec3::UnitY()));
  const double w = 2.0 * M_PI * 0.9;
  std::vector<SegmentMotion> m(2);
  // Shank: R0 = facing * Rz(a) * Rz(-b) (knee flexion bends the shank backwards).
  m[0] = {facing,          Vec3::UnitZ(),          -Vec3::UnitZ(),       {swing, w, 0.0},
          {flex, w, -1.2}, Vec3(0.0, -0.22, 0.05), Vec3(0.0, 0.22, 0.05)};
  // Thigh: R1 = facing * Rz(a).
  m[1] = {facing,        Vec3::UnitZ(),          Vec3::UnitX(),        {swing, w, 0.0},
          {0.0, w, 0.0}, Vec3(0.0, -0.24, 0.07), Vec3(0.0, 0.20, 0.07)};
  return m;
}

/// A vector as a YAML flow list at full precision ("[x, y, z]"), for topologies written by tests.
inline std::string vec(const Vec3& v) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

/// Orientation, segment frame -> Earth.
inline Quat orientation(const SegmentMotion& s, double t) {
  return s.q0 * Quat(Eigen::AngleAxisd(s.th1.value(t), s.n1)) *
         Quat(Eigen::AngleAxisd(s.th2.value(t), s.n2));
}

/// Body-frame angular velocity and acceleration.
inline Vec3 omega(const SegmentMotion& s, double t) {
  const Quat r2(Eigen::AngleAxisd(s.th2.value(t), s.n2));
  return s.th2.rate(t) * s.n2 + s.th1.rate(t) * rotate_inverse(r2, s.n1);
}
inline Vec3 omega_dot(const SegmentMotion& s, double t) {
  const Quat r2(Eigen::AngleAxisd(s.th2.value(t), s.n2));
  const Vec3 n1b = rotate_inverse(r2, s.n1);
  return s.th2.accel(t) * s.n2 + s.th1.accel(t) * n1b -
         s.th2.rate(t) * s.th1.rate(t) * s.n2.cross(n1b);
}

/// Position of joint J_k (k = 0..n) and of IMU k, Earth frame.
inline Vec3 joint_position(const std::vector<SegmentMotion>& m, std::size_t k, double t) {
  Vec3 p = Vec3::Zero();
  for (std::size_t i = 0; i < k; ++i) {
    const Quat q = orientation(m[i], t);
    p += rotate(q, m[i].exit - m[i].entry);
  }
  return p;
}
inline Vec3 imu_position(const std::vector<SegmentMotion>& m, std::size_t k, double t) {
  return joint_position(m, k, t) - rotate(orientation(m[k], t), m[k].entry);
}

/// Second derivative by 4th-order central differences.
template <class F>
Vec3 second_derivative(F f, double t, double h = 1e-3) {
  return (-f(t + 2 * h) + 16.0 * f(t + h) - 30.0 * f(t) + 16.0 * f(t - h) - f(t - 2 * h)) /
         (12.0 * h * h);
}

inline Vec3 joint_acceleration(const std::vector<SegmentMotion>& m, std::size_t k, double t) {
  return second_derivative([&](double x) { return joint_position(m, k, x); }, t);
}

/// What IMU k measures (IMU frame = segment frame): specific force R^T (a - g_E), eq 6.
inline Vec3 specific_force(const std::vector<SegmentMotion>& m, std::size_t k, double t) {
  const Vec3 a = second_derivative([&](double x) { return imu_position(m, k, x); }, t);
  return rotate_inverse(orientation(m[k], t), a - gravity_earth());
}

/// What IMU k measures at time t (IMU frame = segment frame): its angular rate, its specific
/// force (eq 6) and the Earth field `field_earth` in its frame.
inline ImuSample imu_sample(const std::vector<SegmentMotion>& m, std::size_t k, double t,
                            const Vec3& field_earth) {
  ImuSample s;
  s.gyr = omega(m[k], t);
  s.acc = specific_force(m, k, t);
  s.mag = rotate_inverse(orientation(m[k], t), field_earth);
  return s;
}

}  // namespace kinfuse::test
