// Test and benchmark support: closed-form single-segment motions with their exact IMU signals,
// and a runner that feeds a Filter with noisy samples and records its orientation error.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_filters/common.hpp"

namespace kinfuse::filters::testing {

inline constexpr double kDeg = M_PI / 180.0;

/// The Earth field of the simulations: 48 uT, dip 65 deg, in the Earth X-Y plane (eq 13's frame).
inline Vec3 simulated_field_earth() {
  return 48.0 * Vec3(std::cos(65.0 * kDeg), -std::sin(65.0 * kDeg), 0.0);
}

/// The exact state and noiseless IMU signals of a segment at one instant.
struct MotionSample {
  Quat q = Quat::Identity();      ///< E_q, segment to Earth
  Vec3 omega = Vec3::Zero();      ///< S_w, rad/s
  Vec3 omega_dot = Vec3::Zero();  ///< S_w_dot, rad/s^2
  Vec3 dyn_acc = Vec3::Zero();    ///< S_a_DYN of the IMU (eq 6), m/s^2
  Vec3 acc = Vec3::Zero();        ///< S_a, specific force (eq 2 with a1 = 0), m/s^2
  Vec3 mag = Vec3::Zero();        ///< S_B (eq 14), uT
  Vec3 a1_earth = Vec3::Zero();   ///< E_a1, the pivot's acceleration (eq 11), m/s^2
};

/// A rigid segment swinging about a fixed pivot (a1 = 0): E_q(t) = Rz(a) Rx(b) Ry(c) with
/// a, b, c = amp sin(2 pi freq t + phase) each, IMU at S_r1 from the pivot.
struct SwingMotion {
  Quat base = Quat::Identity();                ///< constant rotation applied on the Earth side
  Vec3 amp{0.8, 0.35, 0.5};                    ///< rad, about Z, X, Y
  Vec3 freq{0.9, 0.55, 0.35};                  ///< Hz
  Vec3 phase{0.0, 0.6, 1.3};                   ///< rad
  Vec3 r1{0.04, -0.30, 0.03};                  ///< pivot to IMU, segment frame, m
  Vec3 field_earth = simulated_field_earth();  ///< E_B
  /// E_a1(t) = pivot_acc_amp sin(2 pi pivot_freq t) per axis: a pivot that moves (a segment
  /// carried by its parent; 0 = the fixed pivot).
  Vec3 pivot_acc_amp = Vec3::Zero();  ///< m/s^2, Earth X, Y, Z
  double pivot_freq = 1.1;            ///< Hz

  /// The closed-form kinematics at time t.
  MotionSample at(double t) const {
    Vec3 ang, rate, accel;
    for (int i = 0; i < 3; ++i) {
      const double w = 2.0 * M_PI * freq[i];
      const double s = std::sin(w * t + phase[i]);
      const double c = std::cos(w * t + phase[i]);
      ang[i] = amp[i] * s;
      rate[i] = amp[i] * w * c;
      accel[i] = -amp[i] * w * w * s;
    }
    const Mat3 Rz = Eigen::AngleAxisd(ang[0], Vec3::UnitZ()).toRotationMatrix();
    const Mat3 Rx = Eigen::AngleAxisd(ang[1], Vec3::UnitX()).toRotationMatrix();
    const Mat3 Ry = Eigen::AngleAxisd(ang[2], Vec3::UnitY()).toRotationMatrix();
    // Body rate of R = Rz Rx Ry: w = Ry^T (Rx^T a' e_z + b' e_x) + c' e_y, and its derivative.
    const Vec3 u = Rx.transpose() * (rate[0] * Vec3::UnitZ()) + rate[1] * Vec3::UnitX();
    const Vec3 u_dot = -rate[1] * skew(Vec3::UnitX()) * Rx.transpose() * (rate[0] * Vec3::UnitZ()) +
                       Rx.transpose() * (accel[0] * Vec3::UnitZ()) + accel[1] * Vec3::UnitX();
    MotionSample m;
    m.q = (base * Quat(Rz * Rx * Ry)).normalized();
    m.omega = Ry.transpose() * u + rate[2] * Vec3::UnitY();
    m.omega_dot = -rate[2] * skew(Vec3::UnitY()) * Ry.transpose() * u + Ry.transpose() * u_dot +
                  accel[2] * Vec3::UnitY();
    m.a1_earth = pivot_acc_amp * std::sin(2.0 * M_PI * pivot_freq * t);
    m.dyn_acc = rotate_inverse(m.q, m.a1_earth) + lever_arm_acceleration(m.omega, m.omega_dot, r1);
    m.acc = m.dyn_acc - rotate_inverse(m.q, gravity_earth());  // eqs 2, 6, 7
    m.mag = rotate_inverse(m.q, field_earth);                  // eq 14
    return m;
  }
};

/// A segment held still at orientation q.
struct StillMotion {
  Quat q = Quat::Identity();
  Vec3 r1{0.04, -0.30, 0.03};
  Vec3 field_earth = simulated_field_earth();
  MotionSample at(double /*t*/) const {
    MotionSample m;
    m.q = q;
    m.acc = -rotate_inverse(q, gravity_earth());
    m.mag = rotate_inverse(q, field_earth);
    return m;
  }
};

/// The exact, noiseless FilterInput of `m` at time t, sampled dt after the previous one, with r1
/// and without a1 (E_a1 = 0: the fixed pivot; set it for a moving one).
template <class Motion>
FilterInput exact_input(const Motion& m, double t, double dt) {
  const MotionSample s = m.at(t);
  FilterInput in;
  in.dt = dt;
  in.gyr = s.omega;
  in.acc = s.acc;
  in.mag = s.mag;
  in.r1 = m.r1;
  return in;
}

/// Sensor errors and sampling of a simulated run.
struct RunOptions {
  double duration = 60.0;          ///< s
  double dt = 0.01;                ///< nominal sample period, s
  double jitter = 0.0;             ///< each dt uniform in dt * [1 - jitter, 1 + jitter]
  double gyro_noise = 0.3 * kDeg;  ///< rad/s per sample
  double acc_noise = 0.03;         ///< m/s^2 per sample
  double mag_noise = 0.5;          ///< uT per sample
  Vec3 gyro_bias = Vec3::Zero();   ///< constant, not in the still period, rad/s
  Vec3 a1_bias = Vec3::Zero();     ///< constant error of the E_a1 handed on (a parent's model
                                   ///< error, e.g. soft tissue), m/s^2
  double a1_heading_bias = 0.0;    ///< E_a1 handed on turned by this about Earth Y, rad (a
                                   ///< bias that follows the motion, as soft tissue's does)
  bool use_r1 = true;              ///< hand r1 to the filter
  bool withhold_mag = false;       ///< the field at start-up only (NaN samples after it)
  unsigned seed = 1;
  int record_every = 1;  ///< keep every n-th sample's errors
};

/// Per recorded sample: total orientation error, heading and inclination error (deg), and the
/// true dynamic acceleration of the IMU, |S_a_DYN| (m/s^2).
struct RunResult {
  std::vector<double> t, error_deg, heading_deg, inclination_deg, dyn_acc;
  std::vector<Quat> q_est;
  kinfuse::FilterFlags flags_seen;
};

/// Heading error: the signed angle about Earth Y of q_est q_true*; inclination error: the angle
/// between the estimated and the true up direction in the segment frame (deg).
inline void orientation_errors(const Quat& est, const Quat& truth, double* heading_deg,
                               double* inclination_deg) {
  const Quat e = (est * truth.conjugate()).normalized();
  *heading_deg = twist_angle(e, Vec3::UnitY()) / kDeg;
  const Vec3 up_est = rotate_inverse(est, Vec3::UnitY());
  const Vec3 up_true = rotate_inverse(truth, Vec3::UnitY());
  *inclination_deg = std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0)) / kDeg;
}

/// The still period the filter is started with: the noiseless signals at t = 0 (a still
/// segment, or the swing's instantaneous orientation), with no knowledge of the gyro bias.
template <class Motion>
StillPeriod startup_still(const Motion& motion) {
  const MotionSample m0 = motion.at(0.0);
  StillPeriod still;
  still.acc = -rotate_inverse(m0.q, gravity_earth());
  still.mag = m0.mag;
  still.gyr = Vec3::Zero();
  still.duration = 1.0;
  return still;
}

/// Runs `filter` (initialised here) over `motion` with the sensor errors of `opt`.
template <class Motion>
RunResult run_filter(Filter& filter, const Motion& motion, const RunOptions& opt) {
  filter.initialise(startup_still(motion));
  std::mt19937 rng(opt.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> jit(1.0 - opt.jitter, 1.0 + opt.jitter);
  auto noise = [&](double s) { return Vec3(s * n01(rng), s * n01(rng), s * n01(rng)); };
  RunResult res;
  const std::size_t n_est = static_cast<std::size_t>(opt.duration / opt.dt / opt.record_every) + 2;
  res.t.reserve(n_est);
  res.error_deg.reserve(n_est);
  res.heading_deg.reserve(n_est);
  res.inclination_deg.reserve(n_est);
  res.dyn_acc.reserve(n_est);
  double t = 0.0;
  long k = 0;
  while (t < opt.duration) {
    const double dt = opt.jitter > 0.0 ? opt.dt * jit(rng) : opt.dt;
    t += dt;
    const MotionSample m = motion.at(t);
    FilterInput in;
    in.dt = dt;
    in.gyr = m.omega + opt.gyro_bias + noise(opt.gyro_noise);
    in.acc = m.acc + noise(opt.acc_noise);
    in.mag = opt.withhold_mag ? Vec3::Constant(std::nan("")) : Vec3(m.mag + noise(opt.mag_noise));
    in.a1_earth = m.a1_earth + opt.a1_bias;  // exact unless biased (zero for a fixed pivot)
    if (opt.a1_heading_bias != 0.0) {
      in.a1_earth = Eigen::AngleAxisd(opt.a1_heading_bias, Vec3::UnitY()) * in.a1_earth;
    }
    in.r1 = opt.use_r1 ? motion.r1 : Vec3::Zero();
    const SegmentEstimate& est = filter.step(in);
    res.flags_seen |= est.diagnostics.flags;
    if (++k % opt.record_every == 0) {
      double h = 0.0, inc = 0.0;
      orientation_errors(est.q, m.q, &h, &inc);
      res.t.push_back(t);
      res.error_deg.push_back(angle_between(est.q, m.q) / kDeg);
      res.heading_deg.push_back(h);
      res.inclination_deg.push_back(inc);
      res.dyn_acc.push_back(m.dyn_acc.norm());
    }
  }
  return res;
}

/// Median of a copy of v.
inline double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The values of `v` where `mask_value` exceeds `threshold`.
inline std::vector<double> where_above(const std::vector<double>& v,
                                       const std::vector<double>& mask_value, double threshold) {
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (mask_value[i] > threshold) out.push_back(v[i]);
  }
  return out;
}

}  // namespace kinfuse::filters::testing
