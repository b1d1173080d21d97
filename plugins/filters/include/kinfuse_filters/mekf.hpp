// Plugin `mekf`: a multiplicative (error-state) EKF on the unit quaternion, our improvement on the
// paper's filter. Nominal state: E_q (unit) and the gyroscope bias b (segment frame, rad/s).
// Error state (covariance() order, 6x6): the attitude error dtheta (rad, segment frame, true
// q = q ⊗ exp(dtheta)) and the bias error db (rad/s).
//
//  - Predict: w = (gyro, mean of this and the previous sample) - b;
//    q <- q ⊗ exp(w dt) (exact exponential); error transition
//    F = [R(w dt)^T, -Jr(w dt) dt; 0, I] (Jr: right Jacobian of SO(3)); Q = diag((sigma_g dt)^2,
//    sigma_b^2 dt).
//  - Accelerometer: the kinematic model of eq 2 with a1 rotated in with q (eq 11), w = gyro - b at
//    this sample and w_dot from the differentiated gyroscope (the RateDifferentiator of
//    common.hpp; its noise through r1 is added to R). H = [[S_a_grav]x, -d(w x (w x r1))/dw].
//  - Magnetometer (`mag_update`): `heading`, heading only: the measured field direction
//    is rotated to Earth with q and its horizontal part compared with that of E_B (eq 12): the
//    scalar innovation is the angle about Earth Y between them, so a disturbed field cannot tilt
//    the inclination (sigma: heading_variance() of measurement_gates.hpp); `full_vector` (default;
//    measured better): eq 14, three rows, H = [[q* E_B q]x, 0]. A sample failing the disturbance
//    test (MagDisturbanceDetector) is not used (kMagRejected, kMagDisturbed).
//  - Accelerometer gate, adaptive noise and rest detection (online bias: a zero-rate row on the
//    bias while at rest, kAtRest) from measurement_gates.hpp.
//  - One step is gather (checks, rates, predict, innovations and gates), update (sequential
//    scalar rows) and publish (error injection, reset, estimate).
//  - Updates are sequential scalar updates linearised at the prior; the error is injected into
//    the nominal state and P is reset with G = diag(I - ½[dtheta]x, I). No renormalisation
//    fudge: q is kept unit by construction (exponential map).
#pragma once

#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/orientation_correction.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/smoothing.hpp"
#include "kinfuse_filters/input_validity.hpp"
#include "kinfuse_filters/measurement_gates.hpp"
#include "kinfuse_filters/param_binding.hpp"
#include "kinfuse_filters/quaternion_algebra.hpp"
#include "kinfuse_filters/rate_differentiator.hpp"
#include "kinfuse_filters/startup.hpp"

namespace kinfuse::filters {

/// The multiplicative EKF (see the file comment).
class Mekf final : public Filter, public OrientationCorrectable, public Smoothable {
 public:
  static constexpr int kErr = 6;  ///< error-state size: dtheta (3), db (3)
  /// Error-state offsets.
  static constexpr int kAtt = 0, kBias = 3;
  using ErrVec = Eigen::Matrix<double, kErr, 1>;
  using ErrRow = Eigen::Matrix<double, 1, kErr>;
  using ErrCov = Eigen::Matrix<double, kErr, kErr>;
  using AccJacobian = Eigen::Matrix<double, 3, kErr>;
  using HeadingJacobian = Eigen::Matrix<double, 1, kErr>;

  /// Every parameter, bound to its member by parameter_table().
  struct Settings {
    double gyro_noise = 0.0;            ///< gyro_noise, rad/s
    double bias_noise = 0.0;            ///< gyro_bias_noise, rad/s/sqrt(s)
    double p0_bias = M_PI / 180.0;      ///< initial sigma of the bias error (fixed), rad/s
    double bias_max_rate = 0.0;         ///< acc corrects b below this |w|, 0 = always (fixed)
    double p0_att = 0.05;               ///< initial sigma of the attitude (fixed), rad
    double acc_noise = 0.0;             ///< acc_noise, m/s^2
    double free_base_acc_noise = 0.0;   ///< free_base_acc_noise, m/s^2
    double heading_noise = 0.05;        ///< smallest sigma of the heading row (fixed), rad
    double mag_noise = 0.0;             ///< mag_noise (full_vector rows), 1
    bool heading_updates_bias = false;  ///< heading row corrects b too (fixed: no)
    bool use_mag = true;                ///< use_magnetometer
    bool use_startup_bias = true;       ///< use_startup_bias
    MagUpdate mag_update = MagUpdate::kFullVector;  ///< mag_update
    AccelerometerGate::Settings acc;                ///< acc_gate, free_acc_gate, ...
    MagDisturbanceDetector::Settings mag;           ///< mag_norm_gate, mag_dip_gate, ...
    RestDetector::Settings rest;                    ///< rest_detection, ...
  };

  /// Builds from validated parameters (see parameters()).
  explicit Mekf(const Params& params);
  /// The parameter table.
  static ParamTable<Settings> parameter_table();
  /// The parameter declaration: parameter_table().specs().
  static std::vector<ParamSpec> parameters();

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), kErr, kErr);
  }
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return settings_.use_mag; }
  /// OrientationCorrectable (mekf_correction.cpp): Sigma = R(q) P_att R(q)^T (the error is in
  /// the segment frame); the correction is scalar updates with H = [R(q)^T-rows, 0], injected.
  Mat3 orientation_covariance() const override;
  bool correct_orientation(const OrientationCorrection& c) override;
  /// Smoothable (mekf_smoothing.cpp): smoothing_covariance() is orientation_covariance(); the
  /// backward instance takes over the start-up and estimated biases (negated), the last gyro
  /// sample (negated: the trapezoid of the two samples bounding the interval is then the
  /// forward one's) and P with the bias rows and columns negated.
  Mat3 smoothing_covariance() const override;
  StillPeriod reversed_start() const override;
  bool continue_reversed(const Filter& forward) override;

  /// The estimated gyroscope bias b, rad/s (segment frame), beyond the start-up mean.
  const Vec3& gyro_bias() const { return bias_; }

  /// exp(phi) of the step rotation phi = w dt, with R(phi)^T and the right Jacobian Jr(phi).
  static Quat step_rotation(const Vec3& phi, Mat3* Rt, Mat3* Jr);
  /// Error transition of one predict step with bias-corrected rate w over dt.
  static ErrCov error_transition(const Vec3& omega, double dt);
  /// Eq 2 with eqs 7 and 11: S_a = q* (E_a1 - g_E) q + w x (w x r1) + w_dot x r1.
  static Vec3 accelerometer_model(const Quat& q, const Vec3& omega, const Vec3& omega_dot,
                                  const Vec3& a1_earth, const Vec3& r1);
  /// d(accelerometer_model)/d(dtheta, db) at zero error, with w = gyro - b.
  static AccJacobian accelerometer_jacobian(const Quat& q, const Vec3& omega, const Vec3& a1_earth,
                                            const Vec3& r1);
  /// The heading error (rad): the angle about Earth +Y from the measured field direction
  /// rotated to Earth with q, q S_b q*, to the Earth field direction, both projected on the
  /// horizontal plane. Zero when q is right. *jac (if not null) gets d/d(dtheta, db).
  /// Returns false (no measurement) when either horizontal part is below 0.1 of its vector.
  static bool heading_error(const Quat& q, const Vec3& field_dir_segment,
                            const Vec3& field_dir_earth, double* psi, HeadingJacobian* jac);

  /// The row of the heading update: d psi / d(dtheta, db) restricted to rotations about Earth Y,
  /// -(q* e_y q)^T on dtheta. The exact derivative of heading_error() has tilt components
  /// wherever the field dips (65 deg here), through which heading innovations tilted the
  /// estimate: the cause of mekf's inclination error on fast rotation.
  static HeadingJacobian heading_row(const Quat& q);

 private:
  /// The rows of one step's update, gathered before any is applied (named: acc, mag, rest).
  struct Batch {
    bool use_acc = false;
    bool acc_updates_bias = true;  ///< false: Schmidt update on the attitude only (fast motion)
    Vec3 y_acc = Vec3::Zero();
    double r_acc = 1.0;
    AccJacobian H_acc = AccJacobian::Zero();
    bool acc_on_attitude_only = false;  ///< r1 = 0: H_acc is zero on the bias
    int mag_rows = 0;                   ///< 0, 1 (heading) or 3 (full vector)
    Vec3 y_mag = Vec3::Zero();
    double r_mag = 1.0;
    AccJacobian H_mag = AccJacobian::Zero();
    bool use_rest = false;  ///< zero-rate rows on the bias (at rest)
    Vec3 y_rest = Vec3::Zero();
    double r_rest = 1.0;
    Vec3 gyr = Vec3::Zero();  ///< this sample's rate minus the start-up bias
    Vec3 a1 = Vec3::Zero(), r1 = Vec3::Zero();
  };

  void gather(const FilterInput& in, const InputValidity& v, Batch* b);
  double update(const Batch& b, ErrVec* dx);
  void publish(const FilterInput& in, const InputValidity& v, const Batch& b, const ErrVec& dx,
               double innov2);
  /// Injects the error state dx into q and the bias and resets P with G = diag(I - ½[dθ]x, I).
  void inject(const ErrVec& dx);
  /// b = P h^T (attitude columns only with `h_on_attitude_only`) and h dx; returns h P h^T + r.
  double row_terms(const ErrRow& h, double r, bool h_on_attitude_only, const ErrVec& dx, ErrVec* b,
                   double* hdx) const;
  /// One scalar row of eqs 22-24 (linearised at the prior); with `h_on_attitude_only` (h zero
  /// on the bias) P h^T is formed from the attitude columns alone.
  void row_update(const ErrRow& h, double innovation, double r, bool h_on_attitude_only,
                  ErrVec* dx);
  /// The same as a Schmidt (consider) update: zero gain on the bias.
  void attitude_only_row(const ErrRow& h, double innovation, double r, bool h_on_attitude_only,
                         ErrVec* dx);

  Settings settings_;
  // Run state.
  bool initialised_ = false;
  Quat q_ = Quat::Identity();
  Vec3 bias_ = Vec3::Zero();
  ErrCov P_ = ErrCov::Zero();
  Vec3 startup_bias_ = Vec3::Zero();
  bool heading_free_ = false;  // no magnetometer: no initial variance along the heading
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  Vec3 field_dir_earth_ = Vec3::UnitX();
  Vec3 last_gyr_ = Vec3::Zero();  // last valid gyro sample minus the start-up bias
  bool have_last_gyr_ = false;
  Vec3 omega_dot_ = Vec3::Zero();
  double omega_dot_var_ = 0.0;
  RateDifferentiator differentiator_;
  AccelerometerGate acc_gate_;
  MagDisturbanceDetector mag_detector_;
  RestDetector rest_;
  SegmentEstimate estimate_;
};

}  // namespace kinfuse::filters
