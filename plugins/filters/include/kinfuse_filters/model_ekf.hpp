// The paper's model-based EKF (section 2.3, eqs 15-26) and its accelerometer-as-gravity variant.
//
// State (eq 16), 18 values in this order: S_omega (0-2, rad/s), S_omega_dot (3-5, rad/s^2),
// E_q (6-9, w x y z), E_q_dot (10-13, 1/s), E_q_ddot (14-17, 1/s^2). covariance() is the 18x18 P
// in that order. Measurements (eq 18): z = [S_omega, S_omega_dot, S_a, S_B/|S_B|].
//
// Decisions on the points the paper leaves open (plugins/filters/README.md has the reasons):
//  - Consistency projection after each update: q is normalised, then q_dot = ½ q ⊗ [0, w] and
//    q_ddot = ½ q_dot ⊗ [0, w] + ½ q ⊗ [0, w_dot] are recomputed from the posterior (the
//    definitions behind eq 17), and P is mapped through the Jacobian G of that projection,
//    P ← G P G^T. q_dot and q_ddot are thus exact functions of (w, w_dot, q), the predict of
//    eq 17 is the explicit Euler step q + ½ q ⊗ [0, w] Δt, and P keeps no variance along |q|.
//  - quat_integration: `euler` is eq 17 as printed (q + q_dot Δt); the default `taylor2` adds
//    ½ q_ddot Δt^2 (the paper's own q_ddot state), which removes the half-sample lag of the
//    explicit Euler step (about ½|w|Δt, 1.4 deg at 5 rad/s and 100 Hz).
//  - Because G has zero columns for q_dot and q_ddot and h (eq 19) does not depend on them,
//    the update (eqs 22-24) is carried out exactly on the (w, w_dot, q) block only: the full
//    18-state update followed by the projection gives the same result.
//  - Eqs 22-24 as sequential scalar updates (R diagonal), linearised once at the prior (same
//    result as the batch update, no matrix inverse), P ← P - b b^T / s per row, symmetrised.
//  - h uses the normalised quaternion in eqs 7, 11 and 14 (they are rotations), so the
//    accelerometer cannot pull |q| away from 1.
//  - Magnetometer: eq 14 on the field direction S_B/|S_B| against E_B/|E_B| (eq 12); a sample
//    whose norm differs from |S_B(0)| by more than `mag_norm_gate` is rejected (kMagRejected).
//  - Accelerometer innovation |z_a - h_a| above `acc_gate` is rejected (kAccRejected).
//  - Missing (NaN) measurement rows are skipped; the state never sees them.
#pragma once

#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse_filters/common.hpp"

namespace kinfuse::filters {

/// How the accelerometer is modelled in h_[7-9] (eq 19).
enum class AccelerometerModel {
  kKinematic,    ///< eq 2: S_a1 + w x (w x r1) + w_dot x r1 - S_g (model_ekf)
  kGravityOnly,  ///< S_a = -S_g: the segment's own acceleration is treated as noise (gravity_ekf)
};

/// The EKF of eqs 16-26 with the accelerometer model as a run-time policy; the plugins
/// `model_ekf` and `gravity_ekf` are this class with the two policies.
class QuatRateEkf : public Filter {
 public:
  static constexpr int kStates = 18;  ///< eq 16
  static constexpr int kMeas = 12;    ///< eq 18
  static constexpr int kCore = 10;    ///< (w, w_dot, q): the states h depends on
  static constexpr int kOmega = 0, kOmegaDot = 3, kQuat = 6, kQuatDot = 10, kQuatDdot = 14;

  using State = Eigen::Matrix<double, kStates, 1>;
  using StateCov = Eigen::Matrix<double, kStates, kStates>;
  using Meas = Eigen::Matrix<double, kMeas, 1>;
  using MeasJacobian = Eigen::Matrix<double, kMeas, kStates>;
  using CoreCov = Eigen::Matrix<double, kCore, kCore>;
  using ProjectionJacobian = Eigen::Matrix<double, kStates, kCore>;

  /// What h (eq 19) needs besides the state.
  struct MeasurementContext {
    AccelerometerModel model = AccelerometerModel::kKinematic;
    Vec3 a1_earth = Vec3::Zero();          ///< E_a1 (eq 11), m/s^2
    Vec3 r1 = Vec3::Zero();                ///< S_r1 (eq 2), m
    Vec3 field_dir_earth = Vec3::UnitX();  ///< E_B/|E_B| (eq 12)
  };

  /// Builds from validated parameters (see parameter_specs()).
  QuatRateEkf(const Params& params, AccelerometerModel model);

  /// The parameter declaration of the variant (defaults differ for the accelerometer noise).
  static std::vector<ParamSpec> parameter_specs(AccelerometerModel model);

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), kStates, kStates);
  }
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return use_mag_; }

  /// The state vector x (eq 16) after the last step.
  const State& state() const { return x_; }

  /// Eq 17, f(x, Δt). With `taylor2` the quaternion row is q + q_dot Δt + ½ q_ddot Δt^2
  /// (parameter quat_integration = taylor2) instead of eq 17's q + q_dot Δt.
  static State process(const State& x, double dt, bool taylor2 = false);
  /// Eq 25, A = df/dx at x (hand-written, 89 non-zeros of 324; 93 with taylor2).
  static StateCov process_jacobian(const State& x, double dt, bool taylor2 = false);
  /// The (w, w_dot, q) block of eq 21, A P A^T + diag(q_diag), using only the rows of A that
  /// block needs (the q_dot, q_ddot rows are superseded by the consistency projection).
  static CoreCov predict_core_covariance(const StateCov& P, double dt, const State& q_diag,
                                         bool taylor2 = false);
  /// Eq 19, h(x).
  static Meas measurement(const State& x, const MeasurementContext& ctx);
  /// Eq 26, H = dh/dx at x (hand-written, 48 non-zeros at most).
  static MeasJacobian measurement_jacobian(const State& x, const MeasurementContext& ctx);
  /// h(x) (eq 19) and the (w, w_dot, q) columns of H (eq 26; the others are zero) in one pass.
  static void linearise(const State& x, const MeasurementContext& ctx, Meas* h,
                        Eigen::Matrix<double, kMeas, kCore>* H_core);
  /// The consistency projection (see the file comment): returns the projected state and
  /// writes its Jacobian with respect to (w, w_dot, q) into *G when G is not null.
  static State project(const State& x, ProjectionJacobian* G);

 private:
  void predict(double dt);
  void project_in_place();

  AccelerometerModel model_;
  // Parameters.
  double gyro_noise_, omega_dot_noise_, acc_noise_, free_base_acc_noise_, mag_noise_;
  double acc_gate_, mag_norm_gate_;
  double q_omega_, q_omega_dot_, q_quat_, q_quat_rate_;  // process noise densities
  double p0_omega_dot_, p0_quat_;
  bool use_mag_, use_startup_bias_, taylor2_;
  // Run state.
  bool initialised_ = false;
  State x_ = State::Zero();
  StateCov P_ = StateCov::Zero();
  CoreCov P_core_ = CoreCov::Zero();
  State q_diag_ = State::Zero();  // process noise variances per second
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  Vec3 field_dir_earth_ = Vec3::UnitX();
  double field_norm_ = kMissing;
  Vec3 gyro_bias_ = Vec3::Zero();
  RateDifferentiator differentiator_;
  SegmentEstimate estimate_;
};

/// Plugin `model_ekf`: the paper's filter (accelerometer by eq 2 with a1 and r1).
class ModelEkf final : public QuatRateEkf {
 public:
  explicit ModelEkf(const Params& params) : QuatRateEkf(params, AccelerometerModel::kKinematic) {}
  static std::vector<ParamSpec> parameters() {
    return parameter_specs(AccelerometerModel::kKinematic);
  }
};

/// Plugin `gravity_ekf`: the same EKF with the accelerometer modelled as gravity alone.
class GravityEkf final : public QuatRateEkf {
 public:
  explicit GravityEkf(const Params& params)
      : QuatRateEkf(params, AccelerometerModel::kGravityOnly) {}
  static std::vector<ParamSpec> parameters() {
    return parameter_specs(AccelerometerModel::kGravityOnly);
  }
};

}  // namespace kinfuse::filters
