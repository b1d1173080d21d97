// The model-based EKF of section 2.3 (eqs 16-26) with its documented decisions (header).
#include "kinfuse_filters/model_ekf.hpp"

#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"

namespace kinfuse::filters {
namespace {

constexpr double kDeg = M_PI / 180.0;

const char* owner_name(AccelerometerModel model) {
  return model == AccelerometerModel::kKinematic ? "model_ekf" : "gravity_ekf";
}

}  // namespace

std::vector<ParamSpec> QuatRateEkf::parameter_specs(AccelerometerModel model) {
  const bool kin = model == AccelerometerModel::kKinematic;
  std::vector<ParamSpec> p = {
      param_double("gyro_noise", 0.3 * kDeg, "rad/s", 1e-7, 1.0,
                   "sigma of the gyroscope white noise per sample: R of the w rows of z (eq 18); "
                   "default 0.3 deg/s, a body-worn MEMS gyroscope at 100 Hz"),
      param_double("omega_dot_noise", 1.0, "rad/s^2", 0.0, 1e4,
                   "sigma added to the propagated gyro noise of the differentiated w_dot rows "
                   "(eq 18), for differentiator and model error; default 1 rad/s^2"),
      param_double("acc_noise", kin ? 0.5 : 1.5, "m/s^2", 1e-4, 100.0,
                   kin ? "sigma of the accelerometer rows (eqs 2, 19): sensor noise 0.03 plus "
                         "model error (lever arms, soft tissue, a1 from the chain); default 0.5"
                       : "sigma of the accelerometer rows, gravity-only model: the segment's own "
                         "acceleration is noise; default 1.5 m/s^2 (walking segments)"),
      ekf_acc_gate_param(),
      param_double("mag_noise", 0.05, "1", 1e-5, 10.0,
                   "sigma of the field-direction rows (eq 14 on S_B/|S_B|), dimensionless; "
                   "default 0.05 (about 3 deg, indoor field disturbances)"),
      mag_norm_gate_param(),
      param_double("omega_process_noise", 1.0, "rad/s/sqrt(s)", 1e-6, 1e4,
                   "Q of w beyond w + w_dot dt (eq 17): per step variance this^2 dt"),
      param_double("omega_dot_process_noise", 100.0, "rad/s^2/sqrt(s)", 1e-6, 1e6,
                   "Q of w_dot (random walk, eq 17): angular jerk of human segments, hundreds "
                   "of rad/s^3 in gait"),
      param_double("quat_process_noise", 2e-3, "1/sqrt(s)", 0.0, 10.0,
                   "Q of q beyond q + q_dot dt (eq 17), per quaternion component"),
      param_double("initial_omega_dot_std", 1.0, "rad/s^2", 1e-6, 1e4,
                   "initial sigma of w_dot (P(0)); w starts at the gyro noise"),
      param_double("initial_quat_std", 0.05, "1", 1e-6, 1.0,
                   "initial sigma of each component of q (P(0)) after eq 13"),
      param_string("quat_integration", "taylor2", {"taylor2", "euler"},
                   "quaternion row of eq 17: euler = q + q_dot dt as printed; taylor2 adds "
                   "½ q_ddot dt^2 (removes the half-sample lag of the Euler step)"),
      param_bool("use_magnetometer", true,
                 "use eq 14 (and eq 13 at start-up); false: inclination only, heading drifts"),
      startup_bias_param(),
  };
  if (kin) {
    p.push_back(param_double(
        "free_base_acc_noise", 3.0, "m/s^2", 0.0, 100.0,
        "free base (a1 unknown): a1 is taken as zero and this sigma is added in quadrature to "
        "acc_noise; default 3 m/s^2, trunk acceleration in walking"));
  }
  return p;
}

QuatRateEkf::QuatRateEkf(const Params& params, AccelerometerModel model)
    : model_(model),
      gyro_noise_(params.get_double("gyro_noise")),
      omega_dot_noise_(params.get_double("omega_dot_noise")),
      acc_noise_(params.get_double("acc_noise")),
      free_base_acc_noise_(
          model == AccelerometerModel::kKinematic ? params.get_double("free_base_acc_noise") : 0.0),
      mag_noise_(params.get_double("mag_noise")),
      acc_gate_(params.get_double("acc_gate")),
      mag_norm_gate_(params.get_double("mag_norm_gate")),
      q_omega_(params.get_double("omega_process_noise")),
      q_omega_dot_(params.get_double("omega_dot_process_noise")),
      q_quat_(params.get_double("quat_process_noise")),
      p0_omega_dot_(params.get_double("initial_omega_dot_std")),
      p0_quat_(params.get_double("initial_quat_std")),
      use_mag_(params.get_bool("use_magnetometer")),
      use_startup_bias_(params.get_bool("use_startup_bias")),
      taylor2_(params.get_string("quat_integration") == "taylor2") {
  q_diag_.setZero();
  q_diag_.segment<3>(kOmega).setConstant(q_omega_ * q_omega_);
  q_diag_.segment<3>(kOmegaDot).setConstant(q_omega_dot_ * q_omega_dot_);
  q_diag_.segment<4>(kQuat).setConstant(q_quat_ * q_quat_);
  // Q of q_dot and q_ddot: no effect, the consistency projection supersedes their predict.
}

// ---------------------------------------------------------------------------------------------
// Models and Jacobians

QuatRateEkf::State QuatRateEkf::process(const State& x, double dt, bool taylor2) {
  const Vec3 w = x.segment<3>(kOmega);
  const Vec3 wd = x.segment<3>(kOmegaDot);
  const Vec4 q = x.segment<4>(kQuat);
  const Vec4 qd = x.segment<4>(kQuatDot);
  State f;
  f.segment<3>(kOmega) = w + wd * dt;  // eq 17, f1-3
  f.segment<3>(kOmegaDot) = wd;        // eq 17, f4-6
  f.segment<4>(kQuat) = q + qd * dt;   // eq 17, f7-10
  if (taylor2) f.segment<4>(kQuat) += (0.5 * dt * dt) * x.segment<4>(kQuatDdot);
  f.segment<4>(kQuatDot) = 0.5 * left_matrix_vec(q) * w;  // eq 17, f11-14
  f.segment<4>(kQuatDdot) = 0.5 * (left_matrix_vec(qd) * w + left_matrix_vec(q) * wd);  // f15-18
  return f;
}

QuatRateEkf::StateCov QuatRateEkf::process_jacobian(const State& x, double dt, bool taylor2) {
  const Vec3 w = x.segment<3>(kOmega);
  const Vec3 wd = x.segment<3>(kOmegaDot);
  const Vec4 q = x.segment<4>(kQuat);
  const Vec4 qd = x.segment<4>(kQuatDot);
  StateCov A = StateCov::Zero();  // eq 25
  A.block<3, 3>(kOmega, kOmega).setIdentity();
  A.block<3, 3>(kOmega, kOmegaDot) = dt * Mat3::Identity();
  A.block<3, 3>(kOmegaDot, kOmegaDot).setIdentity();
  A.block<4, 4>(kQuat, kQuat).setIdentity();
  A.block<4, 4>(kQuat, kQuatDot) = dt * Mat4::Identity();
  if (taylor2) A.block<4, 4>(kQuat, kQuatDdot) = (0.5 * dt * dt) * Mat4::Identity();
  A.block<4, 3>(kQuatDot, kOmega) = 0.5 * left_matrix_vec(q);
  A.block<4, 4>(kQuatDot, kQuat) = 0.5 * right_matrix_pure(w);
  A.block<4, 3>(kQuatDdot, kOmega) = 0.5 * left_matrix_vec(qd);
  A.block<4, 3>(kQuatDdot, kOmegaDot) = 0.5 * left_matrix_vec(q);
  A.block<4, 4>(kQuatDdot, kQuat) = 0.5 * right_matrix_pure(wd);
  A.block<4, 4>(kQuatDdot, kQuatDot) = 0.5 * right_matrix_pure(w);
  return A;
}

QuatRateEkf::CoreCov QuatRateEkf::predict_core_covariance(const StateCov& P, double dt,
                                                          const State& q_diag, bool taylor2) {
  // Rows of A for (w, w_dot, q) are [I dtI 0 0 0; 0 I 0 0 0; 0 0 I dtI c] (eq 25; c = ½dt^2 I
  // with taylor2, else 0), so that block of A P A^T (eq 21) needs no other rows of A.
  const double c = taylor2 ? 0.5 * dt * dt : 0.0;
  Eigen::Matrix<double, kCore, kStates> M;  // A_core P
  M.middleRows<3>(kOmega) = P.middleRows<3>(kOmega) + dt * P.middleRows<3>(kOmegaDot);
  M.middleRows<3>(kOmegaDot) = P.middleRows<3>(kOmegaDot);
  M.middleRows<4>(kQuat) =
      P.middleRows<4>(kQuat) + dt * P.middleRows<4>(kQuatDot) + c * P.middleRows<4>(kQuatDdot);
  CoreCov C;  // M A_core^T
  C.middleCols<3>(kOmega) = M.middleCols<3>(kOmega) + dt * M.middleCols<3>(kOmegaDot);
  C.middleCols<3>(kOmegaDot) = M.middleCols<3>(kOmegaDot);
  C.middleCols<4>(kQuat) =
      M.middleCols<4>(kQuat) + dt * M.middleCols<4>(kQuatDot) + c * M.middleCols<4>(kQuatDdot);
  C.diagonal() += q_diag.head<kCore>();  // + W Q W^T, W = I
  return C;
}

void QuatRateEkf::linearise(const State& x, const MeasurementContext& ctx, Meas* h,
                            Eigen::Matrix<double, kMeas, kCore>* H_core) {
  const Vec3 w = x.segment<3>(kOmega);
  const Vec3 wd = x.segment<3>(kOmegaDot);
  const Vec4 q = x.segment<4>(kQuat);
  Mat34 jq_a, jq_b;
  Mat34* pa = H_core != nullptr ? &jq_a : nullptr;
  Mat34* pb = H_core != nullptr ? &jq_b : nullptr;
  const bool kin = ctx.model == AccelerometerModel::kKinematic;
  h->segment<3>(0) = w;   // eq 19, h1-3
  h->segment<3>(3) = wd;  // eq 19, h4-6
  if (kin) {
    // eq 19, h7-9 = eq 2 with eqs 7 and 11: q* (E_a1 - g_E) q + w x (w x r1) + w_dot x r1
    h->segment<3>(6) = rotate_inverse_normalised(q, ctx.a1_earth - gravity_earth(), pa) +
                       lever_arm_acceleration(w, wd, ctx.r1);
  } else {
    h->segment<3>(6) = rotate_inverse_normalised(q, -gravity_earth(), pa);  // -S_g (eq 7)
  }
  h->segment<3>(9) = rotate_inverse_normalised(q, ctx.field_dir_earth, pb);  // eq 14
  if (H_core == nullptr) return;
  auto& H = *H_core;  // eq 26
  H.setZero();
  H.block<3, 3>(0, kOmega).setIdentity();
  H.block<3, 3>(3, kOmegaDot).setIdentity();
  if (kin) {
    H.block<3, 3>(6, kOmega) = centripetal_jacobian(w, ctx.r1);
    H.block<3, 3>(6, kOmegaDot) = -skew(ctx.r1);  // d(w_dot x r1)/d(w_dot)
  }
  H.block<3, 4>(6, kQuat) = jq_a;
  H.block<3, 4>(9, kQuat) = jq_b;
}

QuatRateEkf::Meas QuatRateEkf::measurement(const State& x, const MeasurementContext& ctx) {
  Meas h;
  linearise(x, ctx, &h, nullptr);
  return h;
}

QuatRateEkf::MeasJacobian QuatRateEkf::measurement_jacobian(const State& x,
                                                            const MeasurementContext& ctx) {
  Meas h;
  Eigen::Matrix<double, kMeas, kCore> Hc;
  linearise(x, ctx, &h, &Hc);
  MeasJacobian H = MeasJacobian::Zero();
  H.leftCols<kCore>() = Hc;
  return H;
}

QuatRateEkf::State QuatRateEkf::project(const State& x, ProjectionJacobian* G) {
  const Vec3 w = x.segment<3>(kOmega);
  const Vec3 wd = x.segment<3>(kOmegaDot);
  const Vec4 q = x.segment<4>(kQuat);
  const double n = q.norm();
  const Vec4 qn = q / n;
  const Mat43 Lq = left_matrix_vec(qn);
  State y = x;
  y.segment<4>(kQuat) = qn;
  const Vec4 qd = 0.5 * Lq * w;  // ½ q ⊗ [0, w]
  y.segment<4>(kQuatDot) = qd;
  const Mat43 Lqd = left_matrix_vec(qd);
  y.segment<4>(kQuatDdot) = 0.5 * (Lqd * w + Lq * wd);  // ½ q_dot ⊗ [0, w] + ½ q ⊗ [0, w_dot]
  if (G != nullptr) {
    const Mat4 N = (Mat4::Identity() - qn * qn.transpose()) / n;
    const Mat4 Rw = right_matrix_pure(w);
    G->setZero();
    G->block<3, 3>(kOmega, kOmega).setIdentity();
    G->block<3, 3>(kOmegaDot, kOmegaDot).setIdentity();
    G->block<4, 4>(kQuat, 6) = N;
    const Mat43 g_qd_w = 0.5 * Lq;
    const Mat4 g_qd_q = 0.5 * Rw * N;
    G->block<4, 3>(kQuatDot, kOmega) = g_qd_w;
    G->block<4, 4>(kQuatDot, 6) = g_qd_q;
    G->block<4, 3>(kQuatDdot, kOmega) = 0.5 * (Lqd + Rw * g_qd_w);
    G->block<4, 3>(kQuatDdot, kOmegaDot) = 0.5 * Lq;
    G->block<4, 4>(kQuatDdot, 6) = 0.5 * (Rw * g_qd_q + right_matrix_pure(wd) * N);
  }
  return y;
}

// ---------------------------------------------------------------------------------------------
// The filter

void QuatRateEkf::project_in_place() {
  ProjectionJacobian G;
  x_ = project(x_, &G);
  // P <- G P_core G^T, with the block structure of G (identity on w, w_dot; N on q).
  const CoreCov& C = P_core_;
  const Mat4 N = G.block<4, 4>(kQuat, 6);
  const Mat43 Gdw = G.block<4, 3>(kQuatDot, 0);
  const Mat4 Gdq = G.block<4, 4>(kQuatDot, 6);
  const Mat43 Gddw = G.block<4, 3>(kQuatDdot, 0);
  const Mat43 Gddwd = G.block<4, 3>(kQuatDdot, 3);
  const Mat4 Gddq = G.block<4, 4>(kQuatDdot, 6);
  Eigen::Matrix<double, kCore, kStates> T;  // C G^T
  T.leftCols<6>() = C.leftCols<6>();
  T.middleCols<4>(kQuat).noalias() = C.middleCols<4>(6) * N.transpose();
  T.middleCols<4>(kQuatDot).noalias() =
      C.middleCols<3>(0) * Gdw.transpose() + C.middleCols<4>(6) * Gdq.transpose();
  T.middleCols<4>(kQuatDdot).noalias() = C.middleCols<3>(0) * Gddw.transpose() +
                                         C.middleCols<3>(3) * Gddwd.transpose() +
                                         C.middleCols<4>(6) * Gddq.transpose();
  // Upper block triangle of G T, then mirrored: P is exactly symmetric by construction.
  P_.topRows<6>() = T.topRows<6>();
  P_.block<4, 12>(kQuat, kQuat).noalias() = N * T.block<4, 12>(6, kQuat);
  P_.block<4, 8>(kQuatDot, kQuatDot).noalias() =
      Gdw * T.block<3, 8>(0, kQuatDot) + Gdq * T.block<4, 8>(6, kQuatDot);
  P_.block<4, 4>(kQuatDdot, kQuatDdot).noalias() = Gddw * T.block<3, 4>(0, kQuatDdot) +
                                                   Gddwd * T.block<3, 4>(3, kQuatDdot) +
                                                   Gddq * T.block<4, 4>(6, kQuatDdot);
  for (int i = 6; i < kStates; ++i) {
    for (int j = 0; j < i; ++j) P_(i, j) = P_(j, i);
  }
}

void QuatRateEkf::initialise(const StillPeriod& still) {
  const Startup s = run_startup(still, use_mag_, use_startup_bias_, owner_name(model_));
  x_.setZero();  // standstill: w = 0, w_dot = 0
  x_.segment<4>(kQuat) = to_vec4(s.q0);
  field_earth_ = s.field_earth;
  field_norm_ = s.field_norm;
  field_dir_earth_ = all_finite(field_earth_) ? field_earth_.normalized() : Vec3::UnitX();
  gyro_bias_ = s.gyro_bias;
  P_core_.setZero();
  P_core_.diagonal().segment<3>(kOmega).setConstant(gyro_noise_ * gyro_noise_);
  P_core_.diagonal().segment<3>(kOmegaDot).setConstant(p0_omega_dot_ * p0_omega_dot_);
  P_core_.diagonal().segment<4>(kQuat).setConstant(p0_quat_ * p0_quat_);
  P_.setZero();
  project_in_place();
  differentiator_.reset();
  initialised_ = true;
  estimate_ = SegmentEstimate{};
  estimate_.q = s.q0;
  estimate_.specific_force = still.acc;
  estimate_.diagnostics.covariance_trace = P_.trace();
}

void QuatRateEkf::predict(double dt) {
  P_core_ = predict_core_covariance(P_, dt, q_diag_ * dt, taylor2_);  // eq 21
  x_ = process(x_, dt, taylor2_);                                     // eq 20
}

const SegmentEstimate& QuatRateEkf::step(const FilterInput& in) {
  if (!initialised_) {
    throw UsageError(std::string(owner_name(model_)) + ": step() called before initialise()");
  }
  const bool mag_active = use_mag_ && all_finite(field_earth_);
  const InputValidity v = check_input(in, mag_active);
  FilterDiagnostics& diag = estimate_.diagnostics;
  diag.flags = v.flags;
  if (!v.dt_ok) {
    differentiator_.reset();
    diag.innovation_norm = 0.0;
    return estimate_;
  }

  // The gyro rows of z (eq 18) and the differentiated rate.
  Vec3 z_w = Vec3::Zero();
  Vec3 z_wd = Vec3::Zero();
  bool have_wd = false;
  if (v.gyr_ok) {
    z_w = in.gyr - gyro_bias_;
    have_wd = differentiator_.update(z_w, in.dt, &z_wd);
  } else {
    differentiator_.reset();
  }

  predict(in.dt);

  MeasurementContext ctx;
  ctx.model = model_;
  ctx.a1_earth = (in.a1_known && all_finite(in.a1_earth)) ? in.a1_earth : Vec3::Zero();
  ctx.r1 = all_finite(in.r1) ? in.r1 : Vec3::Zero();
  ctx.field_dir_earth = field_dir_earth_;
  Meas h;                                 // h(x-), eq 23
  Eigen::Matrix<double, kMeas, kCore> H;  // eq 26, (w, w_dot, q) columns
  linearise(x_, ctx, &h, &H);

  // Measurement vector, its variances (R, V = I) and which rows are used.
  Meas y = Meas::Zero();  // innovation z - h(x-)
  Meas r = Meas::Ones();
  bool use[kMeas] = {};
  const double gv = gyro_noise_ * gyro_noise_;
  if (v.gyr_ok) {
    y.segment<3>(0) = z_w - h.segment<3>(0);
    r.segment<3>(0).setConstant(gv);
    use[0] = use[1] = use[2] = true;
  }
  if (have_wd) {
    y.segment<3>(3) = z_wd - h.segment<3>(3);
    r.segment<3>(3).setConstant(gv * differentiator_.noise_gain2() +
                                omega_dot_noise_ * omega_dot_noise_);
    use[3] = use[4] = use[5] = true;
  }
  if (v.acc_ok) {
    const Vec3 ya = in.acc - h.segment<3>(6);
    if (acc_gate_ > 0.0 && ya.norm() > acc_gate_) {
      diag.flags |= FilterFlag::kAccRejected;
    } else {
      y.segment<3>(6) = ya;
      double av = acc_noise_ * acc_noise_;
      if (!in.a1_known) av += free_base_acc_noise_ * free_base_acc_noise_;
      r.segment<3>(6).setConstant(av);
      use[6] = use[7] = use[8] = true;
    }
  }
  if (v.mag_ok) {
    const double norm = in.mag.norm();
    if (mag_norm_gate_ > 0.0 && std::abs(norm / field_norm_ - 1.0) > mag_norm_gate_) {
      diag.flags |= FilterFlag::kMagRejected;
    } else {
      y.segment<3>(9) = in.mag / norm - h.segment<3>(9);
      r.segment<3>(9).setConstant(mag_noise_ * mag_noise_);
      use[9] = use[10] = use[11] = true;
    }
  }

  // Eqs 22-24 as sequential scalar updates on the (w, w_dot, q) block, linearised at x-.
  Eigen::Matrix<double, kCore, 1> dx = Eigen::Matrix<double, kCore, 1>::Zero();
  double innov2 = 0.0;
  for (int i = 0; i < 6; ++i) {
    // Rows 1-6 of H are unit rows (w and w_dot observed directly): P H^T is a column of P.
    if (!use[i]) continue;
    innov2 += y[i] * y[i];
    const Eigen::Matrix<double, kCore, 1> b = P_core_.col(i);
    const double s = b[i] + r[i];
    if (!(s > 0.0)) continue;
    const double e = y[i] - dx[i];
    const Eigen::Matrix<double, kCore, 1> k = b / s;  // eq 22
    dx += k * e;                                      // eq 23
    P_core_.noalias() -= k * b.transpose();           // eq 24
  }
  for (int i = 6; i < kMeas; ++i) {
    if (!use[i]) continue;
    innov2 += y[i] * y[i];
    const Eigen::Matrix<double, 1, kCore> hi = H.row(i);
    const Eigen::Matrix<double, kCore, 1> b = P_core_ * hi.transpose();  // P H^T
    const double s = hi.dot(b) + r[i];                                   // H P H^T + R
    if (!(s > 0.0)) continue;
    const double e = y[i] - hi.dot(dx);               // innovation, linearised at the prior
    const Eigen::Matrix<double, kCore, 1> k = b / s;  // eq 22
    dx += k * e;                                      // eq 23
    P_core_.noalias() -= k * b.transpose();           // eq 24
  }
  P_core_ = 0.5 * (P_core_ + P_core_.transpose()).eval();
  x_.head<kCore>() += dx;
  project_in_place();

  estimate_.q = to_quat(x_.segment<4>(kQuat));
  estimate_.omega = x_.segment<3>(kOmega);
  estimate_.omega_dot = x_.segment<3>(kOmegaDot);
  estimate_.specific_force =
      v.acc_ok ? in.acc : Vec3(measurement(x_, ctx).segment<3>(6));  // eq 8 input
  diag.innovation_norm = std::sqrt(innov2);
  diag.covariance_trace = P_.trace();
  return estimate_;
}

}  // namespace kinfuse::filters
