// QuatRateEkf, the paper's model-based EKF (section 2.3, eqs 15-26) and its
// accelerometer-as-gravity variant.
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
//  - Magnetometer (`mag_update`): `heading` uses only the heading of the field, one
//    scalar row: the angle about Earth Y between the horizontal parts of q S_B q* and E_B, so the
//    inclination comes from the accelerometer alone and a disturbed field cannot tilt it (its
//    sigma is mag_noise over the field's horizontal share: the heading information of the
//    three field rows, heading_variance() in measurement_gates.hpp);
//    `full_vector` (default; measured better) is the paper's eq 14 on the field direction
//    S_B/|S_B| against E_B/|E_B|
//    (eq 12), three rows. Either way a sample that fails the disturbance test
//    (MagDisturbanceDetector: norm and dip against a learned reference) is not used
//    (kMagRejected, kMagDisturbed).
//  - Accelerometer: the AccelerometerGate (innovation gate, tighter for a free segment, with a
//    timeout and adaptive noise) rejects impacts and sustained translation (kAccRejected).
//  - Accelerometer and heading (`acc_heading` in 0..1, model_ekf): with 1 (the paper) the
//    accelerometer rows also correct the heading, through the horizontal part of the modelled
//    acceleration (a1 and the lever-arm terms, eq 2). Below 1 the q columns of each
//    accelerometer row along the heading direction L([0, e_y]) q̂ (the q change of a rotation
//    about Earth Y) are scaled by it; with 0 the row is blind to the heading: the accelerometer
//    corrects the inclination, w and w_dot only, and the heading comes from the magnetometer,
//    the joint constraints and the gyroscope. That is the right model when the horizontal
//    prediction error is not noise but a bias correlated with the motion (soft-tissue motion
//    of the IMU and a1 handed on from a segment that has it).
//  - Heading offset of the model (`acc_heading_offset_learn` T > 0, model_ekf; 0 = off, the
//    paper): over the first T s of heading-informative accelerometer rows the rows are
//    observed, not fused, and the offset beta about Earth Y that explains their residual is
//    learned (AccHeadingOffset, kinfuse_filters/acc_heading_offset.hpp); then the rows use
//    E_a1 turned by -beta. Soft tissue biases the rows' heading by a constant; the offset keeps
//    the start-up's relative heading instead (magnetometer-free chains).
//  - Mean of the model (`acc_model_mean_time` τ > 0, model_ekf; 0 = off, the paper): the
//    accelerometer rows use E_a1 - m instead of E_a1, where m is a first-order running mean
//    (time constant τ) of the modelled IMU acceleration in Earth, E_a1 + R(q-)(w_dot x r1 +
//    w x (w x r1)) at the prior. Over τ a walking body point does not accelerate on average
//    (its mean acceleration is Δv / τ), so m is model error (soft tissue, lever arms, the
//    root's rolling contact) that would otherwise tilt the segment by about atan(|m| / g);
//    the rows keep the model's dynamics above 1/τ. m is treated as an input (no Jacobian).
//  - Rest (RestDetector): the gyro bias subtracted from S_w is re-estimated while at rest
//    (kAtRest).
//  - Gyroscope bias in motion (MotionBias, `motion_bias_time` > 0; off by default, the paper's
//    filter): the integral term of Mahony, Hamel & Pflimlin (2008) on the filter's own
//    corrections, compared in the Earth frame after a low-pass as in VQF (Laidig & Seel 2023).
//    Each step the rotation c_E = 2 vec(q+ ⊗ q-*) from the prior to the posterior after every
//    update and orientation correction is low-passed with the orientation, and the bias moves
//    by -(Δt / motion_bias_time) LP(R)^T LP(c_E / Δt) (kinfuse_filters/motion_bias.hpp has
//    the derivation). Only observed components move: the vertical component of c_E is dropped
//    on a step without a heading observation (magnetometer rows,
//    an orientation correction (a constraint), or accelerometer rows with the joint
//    acceleration handed on (a1 known, horizontal |E_a1| above the rows' sigma: a rotation
//    about Earth Y moves h_a by S_R^T (e_y x E_a1)). No state is added: the cost is a
//    quaternion product, a rotation matrix and two low-passes per step. While at rest the
//    rest estimate (RestDetector's low-pass) takes over from the current bias.
//  - No field at all (no magnetometer columns, or use_magnetometer false): the heading starts
//    as a gauge, the start-up convention with no variance along it and no process noise on it,
//    so accelerometer innovations cannot walk an unobservable heading (a lone segment, a root).
//    The gauge ends at the first heading observation from the chain (an orientation correction
//    of a constraint, or accelerometer rows with a heading-informative joint acceleration handed
//    on, as for the motion bias below): the start-up variance along the heading is restored and
//    the heading is from then on uncertain as with a field withheld (`magnetometer: off`), so
//    the chain's constraints and joint accelerations can hold the relative headings.
//  - Missing (NaN) measurement rows are skipped; the state never sees them.
//  - One step is gather (checks, differentiator, rest, innovations and gates per named row),
//    update (eqs 22-24 on the core block) and publish (projection, estimate, diagnostics).
//
// Parameters (`kinfuse plugins show model_ekf`): the basic set is gyro_noise, acc_noise,
// mag_noise, quat_process_noise, acc_adaptive_noise, free_base_acc_noise, use_magnetometer and
// use_startup_bias; the advanced groups are accelerometer (the gate), process model
// (omega_dot_noise, quat_integration), magnetometer (mag_update and the disturbance detector),
// gyroscope bias (rest detection, bias in motion) and chain (acc_heading, acc_model_mean_time,
// acc_heading_offset_learn).
// The defaults are the robust formulation (the measurement handling above). The preset `paper`
// (filter_params or filter_defaults `preset: paper`) is the paper's formulation: eq 14 on the
// full field direction with a norm gate against the start-up field (mag_norm_gate 0.15) and no
// dip gate, no re-acquisition of the field, no free-segment accelerometer gate, no rest
// detection; configs/lower_body_7_paper.yaml runs it.
#pragma once

#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/heading_shift.hpp"
#include "kinfuse/orientation_correction.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/smoothing.hpp"
#include "kinfuse_filters/acc_heading_offset.hpp"
#include "kinfuse_filters/input_validity.hpp"
#include "kinfuse_filters/measurement_gates.hpp"
#include "kinfuse_filters/motion_bias.hpp"
#include "kinfuse_filters/param_binding.hpp"
#include "kinfuse_filters/quaternion_algebra.hpp"
#include "kinfuse_filters/rate_differentiator.hpp"
#include "kinfuse_filters/startup.hpp"

namespace kinfuse::filters {

/// How the accelerometer is modelled in h_[7-9] (eq 19).
enum class AccelerometerModel {
  kKinematic,    ///< eq 2: S_a1 + w x (w x r1) + w_dot x r1 - S_g (model_ekf)
  kGravityOnly,  ///< S_a = -S_g: the segment's own acceleration is treated as noise (gravity_ekf)
};

/// The EKF of eqs 16-26 with the accelerometer model as a run-time policy; the plugins
/// `model_ekf` and `gravity_ekf` are this class with the two policies.
class QuatRateEkf : public Filter,
                    public OrientationCorrectable,
                    public HeadingShiftable,
                    public Smoothable {
 public:
  static constexpr int kStates = 18;  ///< eq 16
  static constexpr int kMeas = 12;    ///< eq 18
  static constexpr int kCore = 10;    ///< (w, w_dot, q): the states h depends on
  /// State offsets (eq 16).
  static constexpr int kOmega = 0, kOmegaDot = 3, kQuat = 6, kQuatDot = 10, kQuatDdot = 14;
  /// Named measurement rows of z (eq 18): offset of each block and its dimension.
  struct Row {
    static constexpr int kGyr = 0, kGyrDim = 3;          ///< S_w
    static constexpr int kGyrRate = 3, kGyrRateDim = 3;  ///< S_w_dot (differentiated gyro)
    static constexpr int kAcc = 6, kAccDim = 3;          ///< S_a (eq 2)
    static constexpr int kMag = 9, kMagDim = 3;          ///< S_B/|S_B| (eq 14)
  };

  using State = Eigen::Matrix<double, kStates, 1>;
  using StateCov = Eigen::Matrix<double, kStates, kStates>;
  using Meas = Eigen::Matrix<double, kMeas, 1>;
  using MeasJacobian = Eigen::Matrix<double, kMeas, kStates>;
  using CoreVec = Eigen::Matrix<double, kCore, 1>;
  using CoreCov = Eigen::Matrix<double, kCore, kCore>;
  using CoreRow = Eigen::Matrix<double, 1, kCore>;
  using ProjectionJacobian = Eigen::Matrix<double, kStates, kCore>;
  using QuatRows = Eigen::Matrix<double, 4, kCore>;  ///< the q rows of a map on (w, w_dot, q)

  /// Every parameter, bound to its member by parameter_table(); a member that is not a
  /// parameter keeps the initial value given here.
  struct Settings {
    double gyro_noise = 0.0;                        ///< gyro_noise, rad/s
    double omega_dot_noise = 0.0;                   ///< omega_dot_noise, rad/s^2
    double acc_noise = 0.0;                         ///< acc_noise, m/s^2
    double free_base_acc_noise = 0.0;               ///< free_base_acc_noise, m/s^2 (model_ekf only)
    double mag_noise = 0.0;                         ///< mag_noise (full_vector rows), 1
    double heading_noise = 0.05;                    ///< smallest sigma of the heading row, rad
    double q_omega = 1.0;                           ///< Q of w beyond w_dot dt (fixed), rad/s/rt(s)
    double q_omega_dot = 100.0;                     ///< Q of w_dot (fixed), rad/s^2/rt(s)
    double q_quat = 0.0;                            ///< quat_process_noise
    double p0_omega_dot = 1.0;                      ///< initial sigma of w_dot (fixed), rad/s^2
    double p0_quat = 0.05;                          ///< initial sigma of q per component (fixed)
    bool taylor2 = true;                            ///< quat_integration == taylor2
    bool use_mag = true;                            ///< use_magnetometer
    bool use_startup_bias = true;                   ///< use_startup_bias
    MagUpdate mag_update = MagUpdate::kFullVector;  ///< mag_update
    double acc_heading = 1.0;                       ///< acc_heading, 1 (model_ekf only)
    double acc_model_mean_time = 0.0;               ///< acc_model_mean_time, s (model_ekf; 0 off)
    AccHeadingOffset::Settings acc_offset;          ///< acc_heading_offset_*, (model_ekf only)
    AccelerometerGate::Settings acc;                ///< acc_gate, free_acc_gate, ...
    MagDisturbanceDetector::Settings mag;           ///< mag_norm_gate, mag_dip_gate, ...
    RestDetector::Settings rest;                    ///< rest_detection, ...
    MotionBias::Settings motion_bias;               ///< motion_bias_time
  };

  /// What h (eq 19) needs besides the state.
  struct MeasurementContext {
    AccelerometerModel model = AccelerometerModel::kKinematic;
    Vec3 a1_earth = Vec3::Zero();          ///< E_a1 (eq 11), m/s^2
    Vec3 r1 = Vec3::Zero();                ///< S_r1 (eq 2), m
    Vec3 field_dir_earth = Vec3::UnitX();  ///< E_B/|E_B| (eq 12)
  };

  /// Builds from validated parameters (see parameter_specs()).
  QuatRateEkf(const Params& params, AccelerometerModel model);

  /// The parameter table of the variant (defaults differ for the accelerometer noise).
  static ParamTable<Settings> parameter_table(AccelerometerModel model);
  /// The parameter declaration of the variant: parameter_table(model).specs().
  static std::vector<ParamSpec> parameter_specs(AccelerometerModel model);

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  /// The 18x18 P in state order (eq 16); formed from the core block on demand.
  Eigen::Map<const Eigen::MatrixXd> covariance() const override;
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return settings_.use_mag; }
  /// OrientationCorrectable (quat_rate_ekf_correction.cpp): Sigma = H P_qq H^T with
  /// H = 2 R(q)[:, xyz]^T the map from q-space to an Earth-frame rotation vector; the correction
  /// is one more update of eqs 22-24 on the (w, w_dot, q) block, then the projection.
  Mat3 orientation_covariance() const override;
  bool correct_orientation(const OrientationCorrection& c) override;
  /// HeadingShiftable (quat_rate_ekf_correction.cpp): q <- exp(psi e_Y) ⊗ q as q <- L(r) q,
  /// so P_core's q rows and columns are multiplied by L(r) (orthogonal); B_E, the mean of the
  /// model and the motion-bias references turn with it.
  bool shift_heading(double psi) override;
  /// Smoothable (quat_rate_ekf_smoothing.cpp): smoothing_covariance() is
  /// orientation_covariance() (no heading variance while the heading is a gauge: both passes
  /// then share the convention and are averaged); the backward instance takes over w (negated),
  /// w_dot, the gyro bias (negated), the model's mean acceleration and the core covariance with
  /// the w rows and columns negated.
  Mat3 smoothing_covariance() const override;
  StillPeriod reversed_start() const override;
  bool continue_reversed(const Filter& forward) override;

  /// The state vector x (eq 16) after the last step.
  const State& state() const { return x_; }
  /// The settings read from the parameters.
  const Settings& settings() const { return settings_; }
  /// The gyroscope bias subtracted from S_w (start-up mean, then the rest estimate and, with
  /// motion_bias_time > 0, the estimate in motion), rad/s.
  const Vec3& gyro_bias() const { return gyro_bias_; }
  /// The learned heading offset of the accelerometer rows' model (acc_heading_offset_learn), rad;
  /// 0 while learning, when off and when refused.
  double acc_heading_offset() const { return acc_offset_.beta(); }

  /// Eq 17, f(x, Δt). With `taylor2` the quaternion row is q + q_dot Δt + ½ q_ddot Δt^2
  /// (parameter quat_integration = taylor2) instead of eq 17's q + q_dot Δt.
  static State process(const State& x, double dt, bool taylor2 = false);
  /// Eq 25, A = df/dx at x (hand-written, 89 non-zeros of 324; 93 with taylor2).
  static StateCov process_jacobian(const State& x, double dt, bool taylor2 = false);
  /// The (w, w_dot, q) block of eq 21, A P A^T + diag(q_diag), using only the rows of A that
  /// block needs (the q_dot, q_ddot rows are superseded by the consistency projection).
  static CoreCov predict_core_covariance(const StateCov& P, double dt, const State& q_diag,
                                         bool taylor2 = false);
  /// The same block from the core covariance C alone, for P = G C G^T (G the Jacobian of the
  /// last project()): A_core G is a 10x10 block-sparse map M, and the block is M C M^T +
  /// diag(q_diag), so no 18x18 product is formed.
  static CoreCov predict_core_from_core(const CoreCov& C, const ProjectionJacobian& G, double dt,
                                        const State& q_diag, bool taylor2 = false);
  /// The same with G given by the projected state `x` (the result of project()) and the norm
  /// `q_norm` of the q it was projected from: M from the closed forms of G's blocks, so G is
  /// not formed (the filter's predict).
  static CoreCov predict_core_projected(const CoreCov& C, const State& x, double q_norm, double dt,
                                        const State& q_diag, bool taylor2 = false);
  /// Eq 19, h(x).
  static Meas measurement(const State& x, const MeasurementContext& ctx);
  /// Eq 26, H = dh/dx at x (hand-written, 48 non-zeros at most).
  static MeasJacobian measurement_jacobian(const State& x, const MeasurementContext& ctx);
  /// h(x) (eq 19) and the (w, w_dot, q) columns of H (eq 26; the others are zero) in one pass.
  static void linearise(const State& x, const MeasurementContext& ctx, Meas* h,
                        Eigen::Matrix<double, kMeas, kCore>* H_core);
  /// The heading row: psi (rad), the angle about Earth Y from the horizontal part of the
  /// measured field direction rotated to Earth with q, q S_b q*, to that of E_B; *H_q (if not
  /// null) gets heading_row(x). False when either is near vertical.
  static bool heading(const State& x, const Vec3& field_dir_segment, const Vec3& field_dir_earth,
                      double* psi, Eigen::Matrix<double, 1, 4>* H_q);
  /// The row of the heading update, d psi/d q restricted to rotations about Earth Y: the
  /// magnetometer corrects heading only and its innovation cannot tilt the estimate (the exact
  /// d psi/d q has tilt components wherever the field dips).
  static Eigen::Matrix<double, 1, 4> heading_row(const State& x);
  /// The unit direction in q-space of a rotation about Earth Y, L([0, e_y]) q/|q|.
  static Vec4 heading_direction(const Vec4& q);
  /// The consistency projection (see the file comment): returns the projected state and
  /// writes its Jacobian with respect to (w, w_dot, q) into *G when G is not null.
  static State project(const State& x, ProjectionJacobian* G);

 private:
  /// The rows of one step's update, gathered before any of them is applied.
  struct Batch {
    Meas y = Meas::Zero();                  ///< innovations z - h(x-)
    Meas r = Meas::Ones();                  ///< row variances
    bool use[kMeas] = {};                   ///< which rows are used
    Eigen::Matrix<double, kMeas, kCore> H;  ///< core columns of H (eq 26)
    bool use_heading = false;               ///< the heading row (mag_update = heading)
    double y_heading = 0.0, r_heading = 1.0;
    CoreRow H_heading = CoreRow::Zero();
    MeasurementContext ctx;
  };

  /// Ends the heading gauge (no-op with a field or once ended): P_qq gets back the start-up
  /// variance initial_quat_std^2 along the heading direction, and the heading process noise.
  void release_heading_gauge();
  /// project() without zeroing *G first (only its non-zero blocks are written); returns |q|.
  static double project_into(const State& x, State* y, ProjectionJacobian* G);
  /// M C M^T + diag(q_diag) for M = [I dtI 0; 0 I 0; Mq] (eq 21 on the core block).
  static CoreCov predict_core_rows(const CoreCov& C, const QuatRows& Mq, double dt,
                                   const State& q_diag);
  void predict(double dt);
  void gather(const FilterInput& in, const InputValidity& v, Batch* b);
  double update(const Batch& b);
  void publish(const FilterInput& in, const InputValidity& v, const Batch& b, double innov2);
  void project_in_place();
  /// N, the q block of the last projection's Jacobian (for the orientation correction).
  Mat4 last_projection_q_block() const;
  void form_covariance() const;
  double covariance_trace() const;

  AccelerometerModel model_;
  Settings settings_;
  // Run state.
  bool initialised_ = false;
  State x_ = State::Zero();
  CoreCov P_core_ = CoreCov::Zero();
  mutable StateCov P_ = StateCov::Zero();  // G P_core G^T, formed by covariance()
  mutable bool P_stale_ = true;
  Vec4 q_before_projection_ = Vec4::UnitX();  // q before the last projection
  double proj_norm_ = 1.0;                    // its norm
  State q_diag_ = State::Zero();              // process noise variances per second
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  Vec3 field_dir_earth_ = Vec3::UnitX();
  Vec3 gyro_bias_ = Vec3::Zero();
  Vec3 model_acc_mean_ = Vec3::Zero();  // running mean of the modelled IMU acceleration, Earth
  LowpassGainCache model_acc_mean_gain_;
  bool heading_free_ = false;  // no field: the heading is a gauge (no variance along it)
  RateDifferentiator differentiator_;
  AccelerometerGate acc_gate_;
  MagDisturbanceDetector mag_detector_;
  RestDetector rest_;
  MotionBias motion_bias_;
  AccHeadingOffset acc_offset_;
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
