// The VQF-class orientation filter (see vqf.hpp for the algorithm and the paper it follows).
#include "kinfuse_filters/vqf.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::filters {

namespace vqf_detail {

void Butter2::design(double tau_s, double dt_s) {
  tau = tau_s;
  dt = dt_s;
  if (!(tau_s > 0.0)) {  // no filtering
    b0 = 1.0;
    b1 = b2 = a1 = a2 = 0.0;
    return;
  }
  // Cut-off sqrt(2)/(2 pi tau), kept below Nyquist; bilinear transform of the analogue prototype.
  const double fc = std::min(M_SQRT2 / (2.0 * M_PI * tau_s), 0.45 / dt_s);
  const double c = std::tan(M_PI * fc * dt_s);
  const double d = c * c + M_SQRT2 * c + 1.0;
  b0 = c * c / d;
  b1 = 2.0 * b0;
  b2 = b0;
  a1 = 2.0 * (c * c - 1.0) / d;
  a2 = (1.0 - M_SQRT2 * c + c * c) / d;
}

}  // namespace vqf_detail

namespace {

constexpr double kDegree = M_PI / 180.0;
// The inclination bound a corrected estimate relaxes toward (smoothing_covariance()), rad.
constexpr double kInclinationSigma = 1.0 * kDegree;

// Wraps an angle into [-pi, pi].
double wrap_pi(double a) {
  if (a > M_PI) return a - 2.0 * M_PI * std::floor((a + M_PI) / (2.0 * M_PI));
  if (a < -M_PI) return a + 2.0 * M_PI * std::floor((M_PI - a) / (2.0 * M_PI));
  return a;
}

// exp of the rotation vector theta (rad).
Quat rotation_exp(const Vec3& theta) {
  const double a = theta.norm();
  if (a < 1e-9) return Quat(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  const double s = std::sin(0.5 * a) / a;
  return Quat(std::cos(0.5 * a), s * theta.x(), s * theta.y(), s * theta.z());
}

// The rotation by angle a about E's vertical (Y).
Quat rotation_about_y(double a) {
  return Quat(std::cos(0.5 * a), 0.0, std::sin(0.5 * a), 0.0);
}

// Heading of the horizontal part of an E-frame vector: its angle from +X toward -Z (a rotation
// about +Y by d adds d to it).
double heading_of(const Vec3& v) {
  return std::atan2(-v.z(), v.x());
}

Vec3 clip(const Vec3& v, double lim) {
  return v.cwiseMax(-lim).cwiseMin(lim);
}

using Vec9 = Eigen::Matrix<double, 9, 1>;

Vec9 flatten(const Mat3& m) {
  return Eigen::Map<const Vec9>(m.data());
}

Mat3 unflatten(const Vec9& v) {
  return Eigen::Map<const Mat3>(v.data());
}

}  // namespace

std::vector<ParamSpec> Vqf::parameters() {
  const double deg = kDegree;
  // The published VQF's parameters (Laidig & Seel 2023), with its defaults; the basic set first.
  return {
      param_double("tau_acc", 3.0, "s", 0.0, 1e4,
                   "time constant of the accelerometer low-pass in the almost inertial frame "
                   "(second-order Butterworth; paper default 3 s)"),
      param_double("tau_mag", 9.0, "s", 0.0, 1e4,
                   "time constant of the heading correction from the magnetometer (paper 9 s)"),
      param_bool("use_magnetometer", true, "correct the heading from the magnetometer"),
      param_bool("mag_dist_rejection", true,
                 "detect magnetic disturbances (norm, dip) and reject the field while disturbed"),
      param_bool("motion_bias_estimation", true,
                 "estimate the gyro bias in motion from the inclination correction"),
      param_bool("rest_bias_estimation", true, "estimate the gyro bias while at rest"),
      param_string("startup", "published", {"published", "still"},
                   "start-up: \"published\" as the published VQF (no magnetic reference at "
                   "the start, mean-like low-passes and heading gain over the first time "
                   "constants); \"still\" from the still period (eq 13, the still field as the "
                   "first magnetic reference)"),
      param_bool("use_startup_bias", false,
                 "start the bias estimate at the still-period mean rate (StillPeriod::gyr) "
                 "instead of zero (the published start: zero, found by rest detection)"),
      param_bool("compensate_a1", true,
                 "when a1 is known (chain), subtract q* E_a1 q + w x (w x r1) + w_dot x r1 "
                 "(eq 2) from the accelerometer before filtering it")
          .in_group("chain"),
      param_double("bias_sigma_init", 0.5 * deg, "rad/s", 0.0, 1.0,
                   "standard deviation of the initial bias estimate (paper 0.5 deg/s)")
          .in_group("gyroscope bias"),
      param_double("bias_forgetting_time", 100.0, "s", 1e-3, 1e6,
                   "time in which the bias variance grows by (0.1 deg/s)^2 (paper 100 s)")
          .in_group("gyroscope bias"),
      param_double("bias_clip", 2.0 * deg, "rad/s", 0.0, 1.0,
                   "largest bias estimate and bias innovation per axis (paper 2 deg/s)")
          .in_group("gyroscope bias"),
      param_double("bias_sigma_motion", 0.1 * deg, "rad/s", 1e-9, 1.0,
                   "converged bias standard deviation in motion, sets the motion measurement "
                   "noise (paper 0.1 deg/s)")
          .in_group("gyroscope bias"),
      param_double("bias_vertical_forgetting_factor", 1e-4, "1", 0.0, 1.0,
                   "weight of the slow pull of the unobservable vertical bias toward zero in "
                   "motion (paper 0.0001)")
          .in_group("gyroscope bias"),
      param_double("bias_sigma_rest", 0.03 * deg, "rad/s", 1e-9, 1.0,
                   "converged bias standard deviation at rest, sets the rest measurement noise "
                   "(paper 0.03 deg/s)")
          .in_group("gyroscope bias"),
      param_double("rest_min_t", 1.5, "s", 0.0, 1e4,
                   "time the rest conditions must hold before rest is detected (paper 1.5 s)")
          .in_group("rest"),
      param_double("rest_filter_tau", 0.5, "s", 0.0, 1e4,
                   "time constant of the rest-detection low-pass (paper 0.5 s)")
          .in_group("rest"),
      param_double("rest_th_gyr", 2.0 * deg, "rad/s", 0.0, 10.0,
                   "rest threshold on |w - LP(w)| (paper 2 deg/s)")
          .in_group("rest"),
      param_double("rest_th_acc", 0.5, "m/s^2", 0.0, 100.0,
                   "rest threshold on |a - LP(a)| (paper 0.5 m/s^2)")
          .in_group("rest"),
      param_double("mag_current_tau", 0.05, "s", 0.0, 1e4,
                   "time constant of the low-pass on the field's norm and dip before the "
                   "disturbance test, 0: none (paper 0.05 s)")
          .in_group("magnetometer"),
      param_double("mag_ref_tau", 20.0, "s", 0.0, 1e4,
                   "time constant with which the reference norm and dip follow an undisturbed "
                   "field (paper 20 s)")
          .in_group("magnetometer"),
      param_double("mag_norm_th", 0.1, "1", 0.0, 10.0,
                   "relative norm deviation from the reference that counts as a disturbance "
                   "(paper 0.1)")
          .in_group("magnetometer"),
      param_double("mag_dip_th", 10.0 * deg, "rad", 0.0, M_PI,
                   "dip-angle deviation from the reference that counts as a disturbance (paper "
                   "10 deg)")
          .in_group("magnetometer"),
      param_double("mag_new_time", 20.0, "s", 0.0, 1e4,
                   "time a new steady field must be seen in motion to become the reference "
                   "(paper 20 s)")
          .in_group("magnetometer"),
      param_double("mag_new_first_time", 5.0, "s", 0.0, 1e4,
                   "the same when no reference exists yet (no field at start-up; paper 5 s)")
          .in_group("magnetometer"),
      param_double("mag_new_min_gyr", 20.0 * deg, "rad/s", 0.0, 100.0,
                   "smallest rate at which the new-field timer runs (paper 20 deg/s)")
          .in_group("magnetometer"),
      param_double("mag_min_undisturbed_time", 0.5, "s", 0.0, 1e4,
                   "time the field must match the reference before it is accepted again "
                   "(paper 0.5 s)")
          .in_group("magnetometer"),
      param_double("mag_max_rejection_time", 60.0, "s", 0.0, 1e6,
                   "longest time the field is rejected; after it, used with a reduced gain "
                   "(paper 60 s)")
          .in_group("magnetometer"),
      param_double("mag_rejection_factor", 2.0, "1", 1.0, 1e4,
                   "gain divisor after mag_max_rejection_time, and rate at which the rejection "
                   "time is paid back once undisturbed (paper 2)")
          .in_group("magnetometer"),
      param_double("heading_sigma_mag", 1.0 * deg, "rad", 0.0, M_PI,
                   "heading standard deviation of an undisturbed magnetometer, the floor of "
                   "the heading-uncertainty bound in covariance() (not used by the estimate)")
          .in_group("magnetometer"),
      param_bool("mag_heading_check", false,
                 "heading consistency: trust the field for heading only while its heading "
                 "change over mag_heading_window agrees with the gyroscope's (in addition to "
                 "norm and dip; not in the published VQF)")
          .in_group("magnetometer"),
      param_double("mag_heading_window", 2.0, "s", 0.05, 60.0,
                   "window over which the field's heading change is compared with the "
                   "gyroscope's")
          .in_group("magnetometer"),
      param_double("mag_heading_false_alarm", 0.01, "1", 1e-9, 0.5,
                   "rate at which one heading-consistency test fails in a homogeneous field "
                   "with mag_heading_noise (two-sided normal threshold)")
          .in_group("magnetometer"),
      param_double("mag_heading_noise", 2.0 * deg, "rad", 1e-6, 1.0,
                   "standard deviation of the field's heading (mean over window/32) in the "
                   "gyroscope-propagated frame in a homogeneous field: the residual of the "
                   "magnetometer calibration, sensor noise and the inclination error's share")
          .in_group("magnetometer"),
      param_double("mag_heading_gyr_scale", 0.02, "1", 0.0, 1.0,
                   "heading error of the gyroscope per angle turned in the window (scale and "
                   "axis errors) in the heading-consistency test")
          .in_group("magnetometer"),
      param_double("mag_heading_hold", 2.0, "s", 0.0, 600.0,
                   "time the heading-consistency tests must pass after a failure before the "
                   "field corrects the heading again")
          .in_group("magnetometer"),
  };
}

Vqf::Vqf(const Params& p)
    : tau_acc_(p.get_double("tau_acc")),
      tau_mag_(p.get_double("tau_mag")),
      motion_bias_(p.get_bool("motion_bias_estimation")),
      rest_bias_(p.get_bool("rest_bias_estimation")),
      mag_rejection_(p.get_bool("mag_dist_rejection")),
      use_mag_(p.get_bool("use_magnetometer")),
      use_startup_bias_(p.get_bool("use_startup_bias")),
      compensate_a1_(p.get_bool("compensate_a1")),
      published_start_(p.get_string("startup") == "published"),
      bias_sigma_init_(p.get_double("bias_sigma_init")),
      bias_forgetting_time_(p.get_double("bias_forgetting_time")),
      bias_clip_(p.get_double("bias_clip")),
      bias_sigma_motion_(p.get_double("bias_sigma_motion")),
      bias_vertical_forgetting_(p.get_double("bias_vertical_forgetting_factor")),
      bias_sigma_rest_(p.get_double("bias_sigma_rest")),
      rest_min_t_(p.get_double("rest_min_t")),
      rest_filter_tau_(p.get_double("rest_filter_tau")),
      rest_th_gyr_(p.get_double("rest_th_gyr")),
      rest_th_acc_(p.get_double("rest_th_acc")),
      mag_current_tau_(p.get_double("mag_current_tau")),
      mag_ref_tau_(p.get_double("mag_ref_tau")),
      mag_norm_th_(p.get_double("mag_norm_th")),
      mag_dip_th_(p.get_double("mag_dip_th")),
      mag_new_time_(p.get_double("mag_new_time")),
      mag_new_first_time_(p.get_double("mag_new_first_time")),
      mag_new_min_gyr_(p.get_double("mag_new_min_gyr")),
      mag_min_undisturbed_time_(p.get_double("mag_min_undisturbed_time")),
      mag_max_rejection_time_(p.get_double("mag_max_rejection_time")),
      mag_rejection_factor_(p.get_double("mag_rejection_factor")),
      heading_sigma_mag_(p.get_double("heading_sigma_mag")),
      mag_heading_check_(p.get_bool("mag_heading_check")),
      mag_heading_window_(p.get_double("mag_heading_window")),
      mag_heading_false_alarm_(p.get_double("mag_heading_false_alarm")),
      mag_heading_noise_(p.get_double("mag_heading_noise")),
      mag_heading_hold_(p.get_double("mag_heading_hold")),
      mag_heading_gyr_scale_(p.get_double("mag_heading_gyr_scale")) {
  // z with P(|N(0,1)| > z) = erfc(z / sqrt 2) = false-alarm rate (bisection; erfc falls with z).
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / M_SQRT2) > mag_heading_false_alarm_ ? lo : hi) = mid;
  }
  heading_z_ = 0.5 * (lo + hi);
  heading_ok_t_ = mag_heading_hold_;
}

void Vqf::update_coefficients(double dt) {
  acc_coef_.design(tau_acc_, dt);
  rest_coef_.design(rest_filter_tau_, dt);
  auto gain = [dt](double tau) { return tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0; };
  k_mag_ = gain(tau_mag_);
  k_mag_ref_ = gain(mag_ref_tau_);
  mag_coef_.design(mag_current_tau_, dt);
  // Bias Kalman filter: the process noise raises the variance by (0.1 deg/s)^2 in
  // bias_forgetting_time; each measurement noise w is chosen so that the steady-state posterior
  // variance of a random walk observed directly equals sigma^2: w = sigma^4 / v + sigma^2.
  const double s01 = 0.1 * kDegree;
  bias_v_ = s01 * s01 * dt / bias_forgetting_time_;
  bias_p0_ = bias_sigma_init_ * bias_sigma_init_;
  const double pm = bias_sigma_motion_ * bias_sigma_motion_;
  bias_w_motion_ = pm * pm / bias_v_ + pm;
  bias_w_vertical_ = bias_w_motion_ / std::max(bias_vertical_forgetting_, 1e-10);
  const double pr = bias_sigma_rest_ * bias_sigma_rest_;
  bias_w_rest_ = pr * pr / bias_v_ + pr;
}

// A new time step: new coefficients, every low-pass state carried over at its last output.
void Vqf::retime(double dt) {
  const vqf_detail::Butter2 acc_old = acc_coef_, rest_old = rest_coef_, mag_old = mag_coef_;
  update_coefficients(dt);
  acc_lp_state_.retune(acc_old, acc_coef_, acc_lp_);
  R_lp_state_.retune(acc_old, acc_coef_, flatten(R_lp_));
  bias_lp_state_.retune(acc_old, acc_coef_, bias_earth_lp_);
  rest_gyr_state_.retune(rest_old, rest_coef_, rest_gyr_lp_);
  rest_acc_state_.retune(rest_old, rest_coef_, rest_acc_lp_);
  if (mag_lp_started_) mag_lp_state_.retune(mag_old, mag_coef_, Vec2(mag_norm_lp_, mag_dip_lp_));
}

void Vqf::initialise(const StillPeriod& still) {
  if (!all_finite(still.acc) || still.acc.norm() < 1e-6) {
    throw DataError(
        "vqf: start-up (eq 13) needs a finite, non-zero mean accelerometer sample over the "
        "still period");
  }
  const bool have_mag = use_mag_ && all_finite(still.mag) && still.mag.norm() > 0.0;
  Quat q0;
  if (still.q0.has_value()) {
    q0 = still.q0->normalized();
  } else if (have_mag) {
    if (still.mag.normalized().cross(still.acc.normalized()).norm() < 1e-3) {
      throw DataError("vqf: start-up (eq 13): the mean magnetic field is parallel to gravity");
    }
    q0 = startup_orientation(still.acc, still.mag);
  } else {
    q0 = startup_orientation_gravity_only(still.acc);
  }
  bias_ = (use_startup_bias_ && all_finite(still.gyr)) ? clip(still.gyr, bias_clip_) : Vec3::Zero();
  restart(still.acc, have_mag ? still.mag : Vec3(kMissing, kMissing, kMissing), q0,
          published_start_ && !still.q0.has_value());
  rest_gyr_lp_ = all_finite(still.gyr) ? still.gyr : Vec3::Zero();
  reversed_ = false;
  gyr_raw_last_ok_ = false;
  initialised_ = true;
  estimate_ = SegmentEstimate{};
  estimate_.q = q_;
  estimate_.specific_force = still.acc;
}

// Puts every state at its steady value for a body at rest in orientation q0 with mean samples
// acc and mag (mag NaN: no heading reference yet); bias_ is kept. published: the published
// start instead (no orientation, no magnetic reference, mean start of the low-passes).
void Vqf::restart(const Vec3& acc, const Vec3& mag, const Quat& q0, bool published) {
  q_gyr_ = Quat::Identity();
  q_acc_ = published ? Quat::Identity() : q0;
  delta_ = 0.0;
  q_ = q0;
  acc_lp_ = acc;  // q_gyr = identity: I_a = S_a
  R_lp_ = q0.toRotationMatrix();
  const Vec3 b_earth = R_lp_ * bias_;
  bias_earth_lp_ = Vec2(b_earth.x(), b_earth.z());
  bias_P_ = Mat3::Identity() * bias_sigma_init_ * bias_sigma_init_;
  rest_t_ = 0.0;
  rest_ = false;
  mean_start_ = published;
  k_mag_init_ = published ? 1.0 : 0.0;
  if (published) {
    // Reported (earth_field()) as eq 12 gives it; not a reference for the disturbance test.
    field_earth_ = all_finite(mag) ? Vec3(q0 * mag) : Vec3(kMissing, kMissing, kMissing);
    heading_ref_ = 0.0;  // eq 13's convention: E's X along the field's horizontal part
    heading_ref_set_ = true;
    mag_ref_norm_ = 0.0;
    mag_ref_dip_ = 0.0;
    heading_sigma_ = 0.0;
  } else if (all_finite(mag)) {
    field_earth_ = q0 * mag;
    heading_ref_set_ = true;
    heading_ref_ = heading_of(field_earth_);
    mag_ref_norm_ = mag.norm();
    mag_ref_dip_ = std::asin(std::clamp(field_earth_.y() / mag_ref_norm_, -1.0, 1.0));
    heading_sigma_ = heading_sigma_mag_;
  } else {
    field_earth_ = Vec3(kMissing, kMissing, kMissing);
    heading_ref_ = 0.0;
    heading_ref_set_ = false;
    mag_ref_norm_ = 0.0;
    mag_ref_dip_ = 0.0;
    heading_sigma_ = 0.0;
  }
  mag_norm_lp_ = mag_ref_norm_;
  mag_dip_lp_ = mag_ref_dip_;
  mag_lp_started_ = mag_ref_norm_ > 0.0 || published;
  mag_cand_norm_ = -1.0;
  mag_cand_dip_ = 0.0;
  mag_cand_t_ = 0.0;
  mag_undisturbed_t_ = 0.0;
  // The published start counts as a rejection that has already lasted mag_max_rejection_time:
  // until a reference is learned the heading is corrected at the reduced gain, not left open.
  mag_reject_t_ = published ? mag_max_rejection_time_ : 0.0;
  mag_disturbed_ = published;  // the published start: disturbed until a reference is learned
  reset_heading_check();
  w_count_ = 0;
  omega_dot_.setZero();
  last_w_.setZero();
  // The filters' states are settled once the time step is known (first step).
  acc_coef_.dt = 0.0;
  rest_coef_.dt = 0.0;
  incl_sigma_ = kInclinationSigma;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = bias_P_;
  P_(3, 3) = heading_sigma_ * heading_sigma_;
}

void Vqf::update_rest(const Vec3& gyr, const Vec3* acc, double dt) {
  rest_gyr_lp_ = rest_gyr_state_.step(rest_coef_, gyr);  // also the new-field rate gate
  if (!rest_bias_) {  // rest detection is part of the rest bias estimation (published)
    rest_t_ = 0.0;
    rest_ = false;
    return;
  }
  bool still = (gyr - rest_gyr_lp_).squaredNorm() < rest_th_gyr_ * rest_th_gyr_ &&
               rest_gyr_lp_.cwiseAbs().maxCoeff() <= bias_clip_;
  if (acc == nullptr) {  // no accelerometer sample: the gyroscope can end rest, not prolong it
    if (!still) {
      rest_t_ = 0.0;
      rest_ = false;
    }
    return;
  }
  rest_acc_lp_ = rest_acc_state_.step(rest_coef_, *acc);
  still = still && (*acc - rest_acc_lp_).squaredNorm() < rest_th_acc_ * rest_th_acc_;
  if (still) {
    rest_t_ += dt;
    rest_ = rest_t_ >= rest_min_t_;
  } else {
    rest_t_ = 0.0;
    rest_ = false;
  }
}

void Vqf::update_acc(const Vec3& acc, double dt, FilterDiagnostics& diag) {
  // Low-pass in the almost inertial frame I, then the inclination correction toward it.
  acc_lp_ = acc_lp_state_.step(acc_coef_, q_gyr_ * acc);
  const Vec3 a = q_acc_ * acc_lp_;
  const double n = a.norm();
  if (!(n > 1e-9)) return;
  const Vec3 v = a / n;
  // The smallest rotation taking v onto +Y: axis v x Y = [-v_z, 0, v_x], angle acos(v_y).
  const double qw = std::sqrt(std::max(0.0, 0.5 * (1.0 + v.y())));
  Quat corr;
  if (qw > 1e-6) {
    corr = Quat(qw, -0.5 * v.z() / qw, 0.0, 0.5 * v.x() / qw);
  } else {
    corr = Quat(0.0, 1.0, 0.0, 0.0);  // v points down: half a turn about X
  }
  q_acc_ = (corr * q_acc_).normalized();
  diag.innovation_norm = 2.0 * std::acos(std::min(1.0, qw));
  update_bias(v, dt);
}

void Vqf::update_bias(const Vec3& v, double dt) {
  if (!motion_bias_ && !rest_bias_) return;
  const Mat3 R = (q_acc_ * q_gyr_).toRotationMatrix();  // S -> E before the heading
  const Vec3 b_earth = R * bias_;
  R_lp_ = unflatten(R_lp_state_.step(acc_coef_, flatten(R)));
  bias_earth_lp_ = bias_lp_state_.step(acc_coef_, Vec2(b_earth.x(), b_earth.z()));
  // Prediction: the variance grows until bias_sigma_init^2.
  for (int i = 0; i < 3; ++i) {
    if (bias_P_(i, i) < bias_p0_) bias_P_(i, i) += bias_v_;
  }
  Vec3 e;
  Mat3 H;
  Vec3 w;
  if (rest_ && rest_bias_) {
    e = rest_gyr_lp_ - bias_;
    H.setIdentity();
    w.setConstant(bias_w_rest_);
  } else if (motion_bias_) {  // rest_ is false unless rest_bias_ is on
    // The inclination correction of this step, as a rate in E: c/dt with c = [-v_z, 0, v_x].
    // The low-passed E-frame bias it implies is LP(R b) - c/dt (horizontal rows x and z).
    e.x() = bias_earth_lp_.x() + v.z() / dt - R_lp_.row(0).dot(bias_);
    e.y() = -R_lp_.row(1).dot(bias_);
    e.z() = bias_earth_lp_.y() - v.x() / dt - R_lp_.row(2).dot(bias_);
    H = R_lp_;
    w = Vec3(bias_w_motion_, bias_w_vertical_, bias_w_motion_);
  } else {
    return;
  }
  e = clip(e, bias_clip_);
  const Mat3 PHt = bias_P_ * H.transpose();
  Mat3 S = H * PHt;
  S.diagonal() += w;
  const Mat3 K = PHt * S.inverse();
  bias_ = clip(Vec3(bias_ + K * e), bias_clip_);
  bias_P_ -= K * H * bias_P_;
  bias_P_ = 0.5 * (bias_P_ + bias_P_.transpose()).eval();
}

void Vqf::reset_heading_check() {
  heading_ring_count_ = 0;
  heading_ring_pos_ = 0;
  heading_sum_ = 0.0;
  heading_sum_t_ = 0.0;
  turned_sum_ = 0.0;
  heading_started_ = false;
  heading_ok_t_ = mag_heading_hold_;
  heading_stat_ = 0.0;
}

// The heading-consistency test (vqf.hpp): `heading` is the field's heading in the frame of
// q_acc ⊗ q_gyr, which a homogeneous field keeps whatever the body's rotation.
void Vqf::update_heading_check(double heading, double dt) {
  if (!heading_started_) {
    heading_unwrapped_ = heading;
    heading_started_ = true;
  } else {
    heading_unwrapped_ += wrap_pi(heading - heading_last_);
  }
  heading_last_ = heading;
  heading_ok_t_ += dt;
  heading_sum_ += heading_unwrapped_ * dt;
  heading_sum_t_ += dt;
  turned_sum_ += last_w_.norm() * dt;
  if (heading_sum_t_ < mag_heading_window_ / kHeadingSlots) return;
  const double mean = heading_sum_ / heading_sum_t_;
  heading_sum_ = 0.0;
  heading_sum_t_ = 0.0;
  heading_ring_[heading_ring_pos_] = mean;
  turned_ring_[heading_ring_pos_] = turned_sum_;
  turned_sum_ = 0.0;
  heading_ring_pos_ = (heading_ring_pos_ + 1) % (kHeadingSlots + 1);
  heading_ring_count_ = std::min(heading_ring_count_ + 1, kHeadingSlots + 1);
  if (heading_ring_count_ <= kHeadingSlots) return;               // the window is not full yet
  const double change = mean - heading_ring_[heading_ring_pos_];  // the oldest slot
  double turned = -turned_ring_[heading_ring_pos_];               // the K slots after the oldest
  for (const double a : turned_ring_) turned += a;
  const double drift = bias_sigma_vertical_ * mag_heading_window_;
  const double scale = mag_heading_gyr_scale_ * turned;
  const double sigma =
      std::sqrt(2.0 * mag_heading_noise_ * mag_heading_noise_ + drift * drift + scale * scale);
  heading_stat_ = std::abs(change) / (heading_z_ * sigma);
  if (heading_stat_ > 1.0) heading_ok_t_ = 0.0;
}

void Vqf::update_mag(const Vec3& mag, double gyr_norm, double dt, FilterDiagnostics& diag) {
  const Vec3 m = (q_acc_ * q_gyr_) * mag;  // the field in E before the heading offset
  const double norm = m.norm();
  const double dip = std::asin(std::clamp(m.y() / norm, -1.0, 1.0));
  const bool horizontal = std::hypot(m.x(), m.z()) >= 1e-3 * norm;
  if (mag_heading_check_ && horizontal) update_heading_check(heading_of(m), dt);
  if (mag_rejection_) {
    if (!mag_lp_started_) {
      mag_lp_state_.settle(mag_coef_, Vec2(norm, dip));
      mag_lp_started_ = true;
    }
    const Vec2 nd = mag_lp_state_.step(mag_coef_, Vec2(norm, dip));
    mag_norm_lp_ = nd.x();
    mag_dip_lp_ = nd.y();
    // Against the reference.
    if (mag_ref_norm_ > 0.0 &&
        std::abs(mag_norm_lp_ - mag_ref_norm_) < mag_norm_th_ * mag_ref_norm_ &&
        std::abs(mag_dip_lp_ - mag_ref_dip_) < mag_dip_th_) {
      mag_undisturbed_t_ += dt;
      if (mag_undisturbed_t_ >= mag_min_undisturbed_time_) {
        mag_disturbed_ = false;
        mag_ref_norm_ += k_mag_ref_ * (mag_norm_lp_ - mag_ref_norm_);
        mag_ref_dip_ += k_mag_ref_ * (mag_dip_lp_ - mag_ref_dip_);
      }
    } else {
      mag_undisturbed_t_ = 0.0;
      mag_disturbed_ = true;
    }
    // A candidate for a new reference: a field that stays steady while the body moves.
    if (mag_cand_norm_ > 0.0 &&
        std::abs(mag_norm_lp_ - mag_cand_norm_) < mag_norm_th_ * mag_cand_norm_ &&
        std::abs(mag_dip_lp_ - mag_cand_dip_) < mag_dip_th_) {
      if (gyr_norm >= mag_new_min_gyr_) mag_cand_t_ += dt;
      mag_cand_norm_ += k_mag_ref_ * (mag_norm_lp_ - mag_cand_norm_);
      mag_cand_dip_ += k_mag_ref_ * (mag_dip_lp_ - mag_cand_dip_);
      const bool first = mag_ref_norm_ <= 0.0;
      if (mag_disturbed_ &&
          (mag_cand_t_ >= mag_new_time_ || (first && mag_cand_t_ >= mag_new_first_time_))) {
        mag_ref_norm_ = mag_cand_norm_;
        mag_ref_dip_ = mag_cand_dip_;
        mag_disturbed_ = false;
        mag_undisturbed_t_ = mag_min_undisturbed_time_;
        if (first) {
          if (!heading_ref_set_) {  // no field at a still start: the current heading
            heading_ref_ = wrap_pi(heading_of(m) + delta_);
            heading_ref_set_ = true;
            heading_sigma_ = heading_sigma_mag_;
          }
          field_earth_ = rotation_about_y(delta_) * m;
        }
      }
    } else {
      mag_cand_t_ = 0.0;
      mag_cand_norm_ = mag_norm_lp_;
      mag_cand_dip_ = mag_dip_lp_;
    }
  }
  if (!heading_ref_set_) return;  // no heading reference yet
  double k = k_mag_;
  if (mag_rejection_) {
    if (mag_disturbed_) {
      if (mag_reject_t_ <= mag_max_rejection_time_) {
        mag_reject_t_ += dt;
        k = 0.0;
      } else {
        k /= mag_rejection_factor_;
      }
    } else {
      mag_reject_t_ = std::max(mag_reject_t_ - mag_rejection_factor_ * dt, 0.0);
    }
  }
  if (mag_heading_check_ && heading_ok_t_ < mag_heading_hold_) {
    k = 0.0;  // the field's heading change disagrees with the gyroscope's
    diag.flags |= FilterFlag::kMagDisturbed;
  }
  if (k_mag_init_ != 0.0) {  // published start: a gain of at least 1/N at the N-th sample
    if (mag_disturbed_) diag.flags |= FilterFlag::kMagDisturbed;
    k = std::max(k, k_mag_init_);
    k_mag_init_ = k_mag_init_ / (k_mag_init_ + 1.0);
    if (k_mag_init_ * tau_mag_ < dt) k_mag_init_ = 0.0;
  }
  if (k == 0.0) {
    diag.flags |= FilterFlag::kMagDisturbed;
    return;
  }
  if (!horizontal) {  // field vertical: no heading information
    diag.flags |= FilterFlag::kMagRejected;
    return;
  }
  const double e = wrap_pi(heading_ref_ - heading_of(m) - delta_);
  delta_ = wrap_pi(delta_ + k * e);
  heading_sigma_ = (1.0 - k) * heading_sigma_ + k * heading_sigma_mag_;
  diag.innovation_norm = std::hypot(diag.innovation_norm, e);
}

const SegmentEstimate& Vqf::step(const FilterInput& in) {
  if (!initialised_) throw UsageError("vqf: step() called before initialise()");
  FilterDiagnostics& diag = estimate_.diagnostics;
  diag.flags = FilterFlags();
  diag.innovation_norm = 0.0;
  const bool dt_ok = std::isfinite(in.dt) && in.dt > 0.0;
  if (!dt_ok) {
    diag.flags |= FilterFlag::kBadTimeStep;
    w_count_ = 0;
    return estimate_;
  }
  const bool gyr_ok = all_finite(in.gyr);
  const bool acc_ok = all_finite(in.acc) && in.acc.squaredNorm() > 0.0;  // [0 0 0]: no sample
  const bool mag_wanted = use_mag_;
  const bool mag_ok = mag_wanted && all_finite(in.mag) && in.mag.squaredNorm() > 0.0;
  if (!gyr_ok) diag.flags |= FilterFlag::kGyrMissing;
  if (!acc_ok) diag.flags |= FilterFlag::kAccMissing;
  if (mag_wanted && !mag_ok) diag.flags |= FilterFlag::kMagMissing;

  const double dt = in.dt;
  if (acc_coef_.dt == 0.0 && mean_start_) {  // first step after a published start: mean start
    update_coefficients(dt);
    acc_lp_state_.start_mean();
    R_lp_state_.start_mean();
    bias_lp_state_.start_mean();
    rest_gyr_state_.start_mean();
    rest_acc_state_.start_mean();
    mag_lp_state_.start_mean();
    mean_start_ = false;
  } else if (acc_coef_.dt == 0.0) {  // first step after a still start: settle at the start values
    update_coefficients(dt);
    acc_lp_state_.settle(acc_coef_, acc_lp_);
    R_lp_state_.settle(acc_coef_, flatten(R_lp_));
    bias_lp_state_.settle(acc_coef_, bias_earth_lp_);
    rest_gyr_state_.settle(rest_coef_, rest_gyr_lp_);
    rest_acc_lp_ = acc_ok ? in.acc : acc_lp_;
    rest_acc_state_.settle(rest_coef_, rest_acc_lp_);
    if (mag_lp_started_) mag_lp_state_.settle(mag_coef_, Vec2(mag_norm_lp_, mag_dip_lp_));
  } else if (std::abs(dt - acc_coef_.dt) > 1e-3 * acc_coef_.dt) {  // rounding jitter: keep
    retime(dt);
  }

  // Strapdown integration with the bias-corrected rate (the last one if the sample is missing).
  Vec3 w = last_w_;
  if (gyr_ok) {
    // A backward instance (smoothing.hpp) turns over the interval by the rate at its later end:
    // the previous backward sample's.
    w = ((reversed_ && gyr_raw_last_ok_) ? gyr_raw_last_ : in.gyr) - bias_;
    gyr_raw_last_ = in.gyr;
    gyr_raw_last_ok_ = true;
    if (w_count_ >= 1) omega_dot_ = (w - w_prev1_) / dt;
    w_prev1_ = w;
    w_count_ = 1;
    last_w_ = w;
    update_rest(in.gyr, acc_ok ? &in.acc : nullptr, dt);
  } else {
    w_count_ = 0;
    rest_t_ = 0.0;
    rest_ = false;
    gyr_raw_last_ok_ = false;
  }
  q_gyr_ = (q_gyr_ * rotation_exp(w * dt)).normalized();

  // Accelerometer: with a known entry-point acceleration, the modelled part of eq 2 removed.
  const bool a1_ok = all_finite(in.r1) && (!in.a1_known || all_finite(in.a1_earth));
  const Vec3 r1 = all_finite(in.r1) ? in.r1 : Vec3::Zero();
  const Vec3 a1 = (in.a1_known && all_finite(in.a1_earth)) ? in.a1_earth : Vec3::Zero();
  if (acc_ok && a1_ok) {
    Vec3 acc = in.acc;
    if (compensate_a1_ && in.a1_known) {
      const Quat q_pred = rotation_about_y(delta_) * q_acc_ * q_gyr_;
      acc -= transfer_acceleration(rotate_inverse(q_pred, a1), w, omega_dot_, r1);
    }
    update_acc(acc, dt, diag);
    const double k = std::min(1.0, dt / tau_acc_);
    incl_sigma_ = (1.0 - k) * incl_sigma_ + k * kInclinationSigma;
  } else if (acc_ok) {
    diag.flags |= FilterFlag::kAccMissing;
  }

  // Heading-uncertainty bound grows with the vertical bias uncertainty.
  const Mat3 R6 = (q_acc_ * q_gyr_).toRotationMatrix();
  const Vec3 up_s = R6.row(1).transpose();  // E's vertical in S
  bias_sigma_vertical_ = std::sqrt(std::max(0.0, up_s.dot(bias_P_ * up_s)));
  heading_sigma_ += bias_sigma_vertical_ * dt;
  const Vec3 x_s = R6.row(0).transpose(), z_s = R6.row(2).transpose();
  incl_sigma_ +=
      std::sqrt(std::max(0.0, 0.5 * (x_s.dot(bias_P_ * x_s) + z_s.dot(bias_P_ * z_s)))) * dt;
  if (mag_ok) update_mag(in.mag, rest_gyr_lp_.norm(), dt, diag);

  q_ = rotation_about_y(delta_) * q_acc_ * q_gyr_;
  if (!q_.coeffs().allFinite() || !bias_.allFinite() || !bias_P_.allFinite()) {
    // Cannot happen with finite inputs; restart from the current samples if it does.
    bias_.setZero();
    const Vec3 a0 = acc_ok ? in.acc : Vec3(0.0, kGravity, 0.0);
    const bool m0 = mag_ok && in.mag.normalized().cross(a0.normalized()).norm() > 1e-3;
    restart(a0, m0 ? in.mag : Vec3(kMissing, kMissing, kMissing),
            m0 ? startup_orientation(a0, in.mag) : startup_orientation_gravity_only(a0), false);
    diag.flags |= FilterFlag::kReinitialised;
  }
  if (rest_) diag.flags |= FilterFlag::kAtRest;

  P_.topLeftCorner<3, 3>() = bias_P_;
  P_(3, 3) = heading_sigma_ * heading_sigma_;
  diag.covariance_trace = P_.trace();
  estimate_.q = q_;
  estimate_.omega = w;
  estimate_.omega_dot = omega_dot_;
  estimate_.specific_force =
      acc_ok ? in.acc
             : Vec3(transfer_acceleration(rotate_inverse(q_, a1 - gravity_earth()), w, omega_dot_,
                                          r1));
  return estimate_;
}

Mat3 Vqf::smoothing_covariance() const {
  Mat3 P = Mat3::Zero();
  P(0, 0) = P(2, 2) = incl_sigma_ * incl_sigma_;
  P(1, 1) = heading_sigma_ * heading_sigma_;
  return P;
}

StillPeriod Vqf::reversed_start() const {
  if (!initialised_) throw UsageError("vqf: reversed_start() called before initialise()");
  StillPeriod p;
  p.q0 = q_;
  p.acc = rotate_inverse(q_, -gravity_earth());
  if (use_mag_ && all_finite(field_earth_)) p.mag = rotate_inverse(q_, field_earth_);
  p.gyr = -bias_;
  p.duration = rest_min_t_;
  return p;
}

bool Vqf::continue_reversed(const Filter& forward) {
  const auto* f = dynamic_cast<const Vqf*>(&forward);
  if (f == nullptr || !f->initialised_ || !initialised_) return false;
  bias_ = -f->bias_;
  bias_P_ = f->bias_P_;
  const Vec3 b_earth = R_lp_ * bias_;
  bias_earth_lp_ = Vec2(b_earth.x(), b_earth.z());
  rest_gyr_lp_ = -f->rest_gyr_lp_;
  reversed_ = true;
  gyr_raw_last_ = -f->gyr_raw_last_;
  gyr_raw_last_ok_ = f->gyr_raw_last_ok_;
  heading_sigma_ = f->heading_sigma_;
  incl_sigma_ = f->incl_sigma_;
  // The heading reference is the forward one's (its field_earth_ is only reported: it is set
  // when the first reference is learned, before the heading has converged to heading_ref_).
  heading_ref_ = f->heading_ref_;
  heading_ref_set_ = f->heading_ref_set_;
  field_earth_ = f->field_earth_;
  if (f->mag_ref_norm_ > 0.0) {
    mag_ref_norm_ = f->mag_ref_norm_;
    mag_ref_dip_ = f->mag_ref_dip_;
    mag_norm_lp_ = f->mag_norm_lp_;
    mag_dip_lp_ = f->mag_dip_lp_;
    mag_lp_started_ = true;
  }
  P_.topLeftCorner<3, 3>() = bias_P_;
  P_(3, 3) = heading_sigma_ * heading_sigma_;
  return true;
}

}  // namespace kinfuse::filters
