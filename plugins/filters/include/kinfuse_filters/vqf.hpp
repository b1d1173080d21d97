// Plugin `vqf`: a VQF-class orientation filter, this project's own implementation of the algorithm
// published by D. Laidig and T. Seel, "VQF: Highly accurate IMU orientation estimation with bias
// estimation and magnetic disturbance rejection", Information Fusion 91, 2023 (doi
// 10.1016/j.inffus.2022.10.014), with the paper's default parameters. Frames as everywhere in
// kinfuse: E is Y up, E_q maps segment-frame vectors into E.
//
// The estimate is factorised as E_q = R_Y(delta) ⊗ q_acc ⊗ q_gyr:
//  - q_gyr (S -> I): strapdown integration of the bias-corrected gyroscope, q_gyr ⊗ exp((w-b) dt);
//    I is an almost inertial frame (it drifts only with the residual gyro bias);
//  - the accelerometer is rotated into I (I_a = q_gyr S_a q_gyr*), low-passed there by a
//    second-order Butterworth filter of time constant tau_acc (cut-off sqrt(2)/(2 pi tau_acc)),
//    rotated on by q_acc, and q_acc is corrected by the smallest rotation that brings that
//    direction onto +Y (inclination correction; translational accelerations average out in I);
//  - delta: heading offset about the vertical, driven toward the heading of the magnetometer's
//    horizontal part (in the frame of R_Y(0) ⊗ q_acc ⊗ q_gyr) by a first-order filter of time
//    constant tau_mag: the magnetometer never changes the inclination;
//  - magnetic disturbance rejection: norm and dip of the field (low-passed over mag_current_tau)
//    are compared with a reference (norm within mag_norm_th, dip within mag_dip_th); the
//    reference is first the still period's field, then learned while the field is undisturbed
//    (mag_ref_tau) and replaced by a candidate that stayed steady for mag_new_time during motion
//    (re-acquisition after a lasting change); while disturbed the heading is not corrected for
//    up to mag_max_rejection_time, after that with the gain divided by mag_rejection_factor;
//  - heading consistency (mag_heading_check, in addition to norm and dip): the field's heading
//    in the frame of q_acc ⊗ q_gyr (where the gyroscope has already turned the body) stays put
//    in a homogeneous field, whatever the body does; a field whose direction changes (a magnet
//    passing, a building's steel turning the field along a walk) moves it. Its change over
//    mag_heading_window (means over window/32 slots, K = 32 slots apart) is tested against
//    sigma^2 = 2 mag_heading_noise^2 + (sigma_bv window)^2 + (mag_heading_gyr_scale turned)^2
//    (sigma_bv the vertical bias uncertainty of the bias filter, turned the angle the gyroscope
//    turned through in the window: its scale and axis errors): |change| > z sigma with z the
//    two-sided normal quantile of mag_heading_false_alarm (the rate at which one test of a
//    homogeneous field with that noise fails). After a failed test the heading is not corrected
//    until the tests have passed for mag_heading_hold (gyroscope only, as while norm or dip is
//    disturbed);
//  - gyro bias b (S frame): a 3-state Kalman filter, at rest with the low-passed gyroscope as the
//    measurement, in motion with the inclination correction rate against the low-passed
//    rotation (horizontal components; the vertical one only forgets slowly toward zero);
//  - rest (detected only with rest_bias_estimation on, as published; otherwise the motion
//    update runs at rest too): |w - LP(w)| < rest_th_gyr, |a - LP(a)| < rest_th_acc and every
//    |LP(w)| component <= bias_clip for rest_min_t (low-pass time constant rest_filter_tau);
//    the time counts accelerometer samples only (a step without one can end rest, as the
//    gyroscope test fails, but does not prolong it).
// Time step: every coefficient is designed for the step's dt; when dt changes by more than
// 0.1 % they are redesigned and each low-pass state is carried over (retune) so that its output
// does not jump (the published VQF has one fixed sampling time).
// Start-up (`startup`): "published" (default) as the published VQF starts: no orientation and
// no magnetic reference at the start (q_acc = q_gyr = identity, delta = 0); every low-pass
// (accelerometer in I, rotation and bias for the motion bias, rest detection, norm/dip) outputs
// the mean of its samples until they span its time constant and is then settled at that mean;
// the heading gain is at least 1/N at the N-th magnetometer sample while 1/N > dt/tau_mag (the
// first sample sets the heading, E's X along the field's horizontal part as in eq 13); the
// reference norm and dip are learned as a new field (mag_new_first_time); until then the field
// counts as disturbed for longer than mag_max_rejection_time already (the published initial
// state), so the heading is corrected at the reduced gain k_mag / mag_rejection_factor instead
// of not at all (a body that never turns faster than mag_new_min_gyr, e.g. in pure translation
// or slow rotation, would otherwise go a whole minute on the gyroscope alone). "still": E_q(0) from
// the still period (eq 13), the filters settled at the still means, the still field as the first
// magnetic reference. With still.q0 given the "still" start is used (the orientation is known).
// Both start the bias at zero as the published VQF does (rest detection finds it within
// rest_min_t of rest), or at the still-period mean when use_startup_bias is on.
// Chain use (`compensate_a1`, on by default): when the input has a known entry-point acceleration
// (a1_known), the modelled part of eq 2, q* E_a1 q + w x (w x r1) + w_dot x r1 (segment frame,
// w_dot from the differentiated gyroscope), is subtracted from the accelerometer before it is
// filtered, so that what remains is -S_g. For a free base (a1_known false) the raw sample is used.
// covariance(): 4x4, state order [b_x, b_y, b_z, heading]: the Kalman covariance of the gyro-bias
// estimate b (S frame, (rad/s)^2) and, in the last diagonal entry, a bound on the heading
// variance (rad^2): its standard deviation grows by the vertical bias uncertainty times dt while
// the heading is not corrected and relaxes toward heading_sigma_mag with the heading gain when it
// is. Off-diagonal entries between bias and heading are zero.
// Smoothing (smoothing.hpp): the inclination bound s_i starts at kInclinationSigma (1 deg, the
// accuracy of an accelerometer inclination in everyday motion), grows by the horizontal bias
// uncertainty times dt and relaxes toward kInclinationSigma with the gain dt / tau_acc at every
// accelerometer correction, as the heading bound does with the magnetometer.
// Flags: kMagDisturbed while the field is rejected; kAtRest while rest is detected; missing or
// non-finite samples as the other plugins (kGyrMissing, kAccMissing, kMagMissing, kBadTimeStep);
// kReinitialised if the state became non-finite and was restarted from the current samples.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/smoothing.hpp"

namespace kinfuse::filters {

namespace vqf_detail {

/// Coefficients of a second-order Butterworth low-pass (bilinear transform), direct form II
/// transposed: y = b0 x + s1, s1 <- b1 x - a1 y + s2, s2 <- b2 x - a2 y.
struct Butter2 {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
  double tau = 0.0, dt = 0.0;  ///< the time constant and time step they were made for, s
  /// Designs for time constant tau (cut-off sqrt(2)/(2 pi tau)) at time step dt.
  void design(double tau_s, double dt_s);
};

/// The state of one Butterworth filter on a fixed-size Eigen object T.
template <class T>
struct Butter2State {
  T s1 = T::Zero();
  T s2 = T::Zero();
  int n = -1;         ///< samples averaged in the mean start phase; -1: filtering
  T sum = T::Zero();  ///< their sum
  /// Sets the state so that the output stays at x0 for a constant input x0.
  void settle(const Butter2& c, const T& x0) {
    s2 = (c.b2 - c.a2) * x0;
    s1 = (c.b1 - c.a1) * x0 + s2;
    n = -1;
  }
  /// Starts the published start phase: the output is the mean of the samples so far until
  /// they span the time constant (n dt >= tau), then the filter is settled at that mean.
  void start_mean() {
    n = 0;
    sum.setZero();
  }
  /// Carries the state over from coefficients `from` to `to` (a new time step) so that a filter
  /// settled at output y stays at y and a transient keeps its deviation from it: the steady-state
  /// parts of s1 and s2, (1 - b0) y and (b2 - a2) y, are exchanged for the new ones.
  void retune(const Butter2& from, const Butter2& to, const T& y) {
    if (n >= 0) return;  // mean start: no filter state yet
    s1 += (from.b0 - to.b0) * y;
    s2 += ((to.b2 - to.a2) - (from.b2 - from.a2)) * y;
  }
  /// Filters one sample.
  T step(const Butter2& c, const T& x) {
    if (n >= 0) {
      ++n;
      sum += x;
      const T y = sum / static_cast<double>(n);
      if (n * c.dt >= c.tau) settle(c, y);
      return y;
    }
    const T y = c.b0 * x + s1;
    s1 = c.b1 * x - c.a1 * y + s2;
    s2 = c.b2 * x - c.a2 * y;
    return y;
  }
};

}  // namespace vqf_detail

/// The VQF-class filter (see the file comment).
class Vqf final : public Filter, public Smoothable {
 public:
  /// Builds from validated parameters (see parameters()).
  explicit Vqf(const Params& params);
  /// The parameter declaration (the paper's defaults).
  static std::vector<ParamSpec> parameters();

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), 4, 4);
  }
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return use_mag_; }

  // Smoothable (smoothing.hpp): Earth-frame diag(s_i^2, s_h^2, s_i^2) with s_h the heading bound
  // of covariance() and s_i the inclination bound (see the file comment); the reversed start
  // carries E_q, the field and the negated bias, continue_reversed() the bias covariance, both
  // bounds and the field references.
  Mat3 smoothing_covariance() const override;
  StillPeriod reversed_start() const override;
  bool continue_reversed(const Filter& forward) override;

  /// The gyro-bias estimate b, rad/s, segment frame.
  const Vec3& gyro_bias() const { return bias_; }
  /// The heading offset delta about E's Y axis, rad.
  double heading_offset() const { return delta_; }
  /// True while rest is detected.
  bool at_rest() const { return rest_; }
  /// True while the field is classed as disturbed.
  bool mag_disturbed() const { return mag_disturbed_; }
  /// True while the heading-consistency test distrusts the field (mag_heading_check).
  bool mag_heading_inconsistent() const { return heading_ok_t_ < mag_heading_hold_; }
  /// The last heading-consistency statistic: |change over the window| / threshold (> 1: failed).
  double mag_heading_statistic() const { return heading_stat_; }
  /// The current reference norm of the field (same unit as S_B) and dip angle (rad, + up).
  double mag_ref_norm() const { return mag_ref_norm_; }
  double mag_ref_dip() const { return mag_ref_dip_; }
  /// The inclination-only part of the estimate, q_acc ⊗ q_gyr (S -> E before the heading).
  Quat quat_6d() const { return q_acc_ * q_gyr_; }

 private:
  using Mat4 = Eigen::Matrix<double, 4, 4>;
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Vec2 = Eigen::Matrix<double, 2, 1>;

  void update_coefficients(double dt);
  void retime(double dt);
  void restart(const Vec3& acc, const Vec3& mag, const Quat& q0, bool published);
  void update_rest(const Vec3& gyr, const Vec3* acc, double dt);
  void update_acc(const Vec3& acc, double dt, FilterDiagnostics& diag);
  void update_bias(const Vec3& acc_earth, double dt);
  void update_mag(const Vec3& mag, double gyr_norm, double dt, FilterDiagnostics& diag);
  void update_heading_check(double heading, double dt);
  void reset_heading_check();

  // Parameters (SI units inside).
  double tau_acc_, tau_mag_;
  bool motion_bias_, rest_bias_, mag_rejection_, use_mag_, use_startup_bias_, compensate_a1_;
  bool published_start_;
  double bias_sigma_init_, bias_forgetting_time_, bias_clip_, bias_sigma_motion_;
  double bias_vertical_forgetting_, bias_sigma_rest_;
  double rest_min_t_, rest_filter_tau_, rest_th_gyr_, rest_th_acc_;
  double mag_current_tau_, mag_ref_tau_, mag_norm_th_, mag_dip_th_, mag_new_time_;
  double mag_new_first_time_, mag_new_min_gyr_, mag_min_undisturbed_time_;
  double mag_max_rejection_time_, mag_rejection_factor_, heading_sigma_mag_;
  bool mag_heading_check_;
  double mag_heading_window_, mag_heading_false_alarm_, mag_heading_noise_, mag_heading_hold_;
  double mag_heading_gyr_scale_;
  double heading_z_ = 0.0;  // two-sided normal quantile of mag_heading_false_alarm

  // Time-step dependent coefficients (recomputed when dt changes by more than 0.1 %).
  vqf_detail::Butter2 acc_coef_, rest_coef_, mag_coef_;
  double k_mag_ = 0.0, k_mag_ref_ = 0.0;
  double bias_v_ = 0.0, bias_w_motion_ = 0.0, bias_w_vertical_ = 0.0, bias_w_rest_ = 0.0;
  double bias_p0_ = 0.0;

  // State.
  bool initialised_ = false;
  bool mean_start_ = false;        // the published start phase of the low-passes is pending
  Quat q_gyr_ = Quat::Identity();  // S -> I
  Quat q_acc_ = Quat::Identity();  // I -> E before the heading offset
  double delta_ = 0.0;             // heading offset about Y, rad
  Quat q_ = Quat::Identity();      // E_q
  vqf_detail::Butter2State<Vec3> acc_lp_state_;
  Vec3 acc_lp_ = Vec3::Zero();  // the low-passed I_a
  Vec3 bias_ = Vec3::Zero();
  Mat3 bias_P_ = Mat3::Zero();
  vqf_detail::Butter2State<Vec9> R_lp_state_;
  vqf_detail::Butter2State<Vec2> bias_lp_state_;
  Vec2 bias_earth_lp_ = Vec2::Zero();
  Mat3 R_lp_ = Mat3::Identity();
  // Rest detection.
  vqf_detail::Butter2State<Vec3> rest_gyr_state_, rest_acc_state_;
  Vec3 rest_gyr_lp_ = Vec3::Zero();
  Vec3 rest_acc_lp_ = Vec3::Zero();
  double rest_t_ = 0.0;
  bool rest_ = false;
  // Magnetometer.
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  double heading_ref_ = 0.0;                     // heading of E_B's horizontal part, rad
  bool heading_ref_set_ = false;                 // heading_ref_ is defined
  double k_mag_init_ = 0.0;                      // published start: the 1/N heading gain
  vqf_detail::Butter2State<Vec2> mag_lp_state_;  // norm and dip, low-passed over mag_current_tau
  double mag_norm_lp_ = 0.0, mag_dip_lp_ = 0.0;
  double mag_ref_norm_ = 0.0, mag_ref_dip_ = 0.0;
  double mag_cand_norm_ = -1.0, mag_cand_dip_ = 0.0, mag_cand_t_ = 0.0;
  double mag_undisturbed_t_ = 0.0, mag_reject_t_ = 0.0;
  bool mag_disturbed_ = false, mag_lp_started_ = false;
  double heading_sigma_ = 0.0;  // the heading-uncertainty bound, rad
  double incl_sigma_ = 0.0;     // the inclination-uncertainty bound, rad (smoothing)
  // Smoothing: a backward instance (continue_reversed) turns by the previous sample's rate.
  bool reversed_ = false;
  Vec3 gyr_raw_last_ = Vec3::Zero();  // the last finite gyroscope sample
  bool gyr_raw_last_ok_ = false;      // it was the sample of the last step
  double bias_sigma_vertical_ = 0.0;  // sqrt of the vertical bias variance, rad/s
  // Heading consistency: the field's heading in the frame of q_acc ⊗ q_gyr, unwrapped, as means
  // over slots of window / kHeadingSlots, in a ring holding kHeadingSlots + 1 of them.
  static constexpr int kHeadingSlots = 32;
  std::array<double, kHeadingSlots + 1> heading_ring_{};
  std::array<double, kHeadingSlots + 1> turned_ring_{};  // angle turned per slot, rad
  double turned_sum_ = 0.0;
  int heading_ring_count_ = 0, heading_ring_pos_ = 0;
  double heading_sum_ = 0.0, heading_sum_t_ = 0.0;
  double heading_unwrapped_ = 0.0, heading_last_ = 0.0;
  bool heading_started_ = false;
  double heading_ok_t_ = 0.0;  // time since the last failed test, s
  double heading_stat_ = 0.0;
  // Angular acceleration for the eq-2 compensation (three-point backward difference).
  Vec3 w_prev1_ = Vec3::Zero(), w_prev2_ = Vec3::Zero(), omega_dot_ = Vec3::Zero();
  double dt_prev_ = 0.0;
  int w_count_ = 0;
  Vec3 last_w_ = Vec3::Zero();  // the last valid bias-corrected rate

  Mat4 P_ = Mat4::Zero();
  SegmentEstimate estimate_;
};

}  // namespace kinfuse::filters
