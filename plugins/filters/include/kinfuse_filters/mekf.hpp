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
//  - Magnetometer: heading only. The measured field direction is rotated to Earth with q and its
//    horizontal part compared with that of E_B (eq 12): the scalar innovation is the angle about
//    Earth Y between them, so a disturbed field cannot tilt the inclination.
//  - Updates are sequential scalar updates linearised at the prior; the error is injected into
//    the nominal state and P is reset with G = diag(I - ½[dtheta]x, I). No renormalisation
//    fudge: q is kept unit by construction (exponential map).
#pragma once

#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse_filters/common.hpp"

namespace kinfuse::filters {

/// The multiplicative EKF (see the file comment).
class Mekf final : public Filter {
 public:
  static constexpr int kErr = 6;  ///< error-state size: dtheta (3), db (3)
  using ErrCov = Eigen::Matrix<double, kErr, kErr>;
  using AccJacobian = Eigen::Matrix<double, 3, kErr>;
  using HeadingJacobian = Eigen::Matrix<double, 1, kErr>;

  /// Builds from validated parameters (see parameters()).
  explicit Mekf(const Params& params);
  /// The parameter declaration.
  static std::vector<ParamSpec> parameters();

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), kErr, kErr);
  }
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return use_mag_; }

  /// The estimated gyroscope bias b, rad/s (segment frame).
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

 private:
  void scalar_update(const Eigen::Matrix<double, 1, kErr>& h, double innovation, double r,
                     Eigen::Matrix<double, kErr, 1>* dx);

  // Parameters.
  double gyro_noise_, bias_noise_, acc_noise_, free_base_acc_noise_, acc_gate_;
  double heading_noise_, mag_norm_gate_, p0_att_, p0_bias_;
  bool use_mag_, use_startup_bias_;
  // Run state.
  bool initialised_ = false;
  Quat q_ = Quat::Identity();
  Vec3 bias_ = Vec3::Zero();
  ErrCov P_ = ErrCov::Zero();
  Vec3 startup_bias_ = Vec3::Zero();
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  Vec3 field_dir_earth_ = Vec3::UnitX();
  double field_norm_ = kMissing;
  Vec3 last_gyr_ = Vec3::Zero();  // last valid gyro sample minus the start-up bias
  bool have_last_gyr_ = false;
  Vec3 omega_dot_ = Vec3::Zero();
  double omega_dot_var_ = 0.0;
  RateDifferentiator differentiator_;
  SegmentEstimate estimate_;
};

}  // namespace kinfuse::filters
