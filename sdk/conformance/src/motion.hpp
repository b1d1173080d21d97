// Synthetic rotational motion of one segment with exact sensor readings, for the filter checks:
// a body turning about a fixed point (no linear acceleration, r1 = 0), so the accelerometer
// reads the specific force of gravity alone (eq 2 with a1 = 0, r1 = 0) and the magnetometer the
// Earth field rotated into the segment frame (eq 14).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::conformance::internal {

/// The Earth field of the checks: in the X-Y plane of E (Z is normal to gravity and field),
/// pointing to +X with a 60 degree dip, uT.
inline Vec3 check_earth_field() {
  const double dip = 60.0 * M_PI / 180.0;
  return 48.0 * Vec3(std::cos(dip), -std::sin(dip), 0.0);
}

/// A uniformly random unit quaternion.
inline Quat random_orientation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

/// Still readings of a segment at orientation q (segment to Earth).
inline StillPeriod still_at(const Quat& q) {
  StillPeriod s;
  s.acc = rotate_inverse(q, -gravity_earth());
  s.mag = rotate_inverse(q, check_earth_field());
  s.gyr = Vec3::Zero();
  s.duration = 1.0;
  return s;
}

/// A recorded motion: the inputs the filter sees and the true orientation after each step.
struct Motion {
  Quat q0 = Quat::Identity();
  std::vector<FilterInput> inputs;
  std::vector<Quat> truth;
};

/// Options of make_motion().
struct MotionOptions {
  int steps = 2000;
  double dt_min = 0.01;  ///< each step's dt is uniform in [dt_min, dt_max]
  double dt_max = 0.01;
  double rate_amplitude = 1.5;  ///< rad/s, per axis
  double gyr_noise = 0.0;       ///< rad/s, standard deviation
  double acc_noise = 0.0;       ///< m/s^2
  double mag_noise = 0.0;       ///< uT
  unsigned seed = 1;
};

/// A smooth random rotation: each axis' rate is a sum of three sinusoids.
inline Motion make_motion(const MotionOptions& o) {
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  double freq[3][3];
  double phase[3][3];
  for (auto& row : freq)
    for (double& f : row) f = 0.1 + 0.9 * u(rng);
  for (auto& row : phase)
    for (double& p : row) p = 2.0 * M_PI * u(rng);
  auto rate = [&](double t) {
    Vec3 w;
    for (int a = 0; a < 3; ++a) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += std::sin(2.0 * M_PI * freq[a][k] * t + phase[a][k]);
      w[a] = o.rate_amplitude * s / 3.0;
    }
    return w;
  };
  Motion m;
  m.q0 = random_orientation(rng);
  Quat q = m.q0;
  double t = 0.0;
  m.inputs.reserve(static_cast<std::size_t>(o.steps));
  m.truth.reserve(static_cast<std::size_t>(o.steps));
  for (int i = 0; i < o.steps; ++i) {
    const double dt = o.dt_min + (o.dt_max - o.dt_min) * u(rng);
    // Exact integration over the step with the midpoint rate (segment frame).
    const Vec3 w_mid = rate(t + 0.5 * dt);
    const double angle = w_mid.norm() * dt;
    if (angle > 0.0) q = (q * Quat(Eigen::AngleAxisd(angle, w_mid.normalized()))).normalized();
    t += dt;
    FilterInput in;
    in.dt = dt;
    in.gyr = rate(t) + o.gyr_noise * Vec3(n(rng), n(rng), n(rng));
    in.acc = rotate_inverse(q, -gravity_earth()) + o.acc_noise * Vec3(n(rng), n(rng), n(rng));
    in.mag = rotate_inverse(q, check_earth_field()) + o.mag_noise * Vec3(n(rng), n(rng), n(rng));
    in.a1_earth = Vec3::Zero();
    in.a1_known = true;
    in.r1 = Vec3::Zero();
    m.inputs.push_back(in);
    m.truth.push_back(q);
  }
  return m;
}

/// Angle between the estimated and the true up direction (tilt error), rad. Normalises the
/// estimate first, so that it measures direction only.
inline double tilt_error(const Quat& estimate, const Quat& truth) {
  const Quat e = estimate.normalized();
  const Vec3 up_est = rotate_inverse(e, Vec3::UnitY());
  const Vec3 up_true = rotate_inverse(truth, Vec3::UnitY());
  return std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0));
}

/// True when every coefficient of q is finite.
inline bool finite(const Quat& q) {
  return q.coeffs().allFinite();
}

}  // namespace kinfuse::conformance::internal
