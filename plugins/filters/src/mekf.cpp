// The multiplicative EKF (see mekf.hpp).
#include "kinfuse_filters/mekf.hpp"

#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"

namespace kinfuse::filters {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

std::vector<ParamSpec> Mekf::parameters() {
  return {
      param_double("gyro_noise", 0.3 * kDeg, "rad/s", 1e-7, 1.0,
                   "sigma of the gyroscope white noise per sample: attitude process noise "
                   "(sigma dt)^2 per step; default 0.3 deg/s (body-worn MEMS, 100 Hz)"),
      param_double("gyro_bias_noise", 2e-4, "rad/s/sqrt(s)", 0.0, 1.0,
                   "bias random walk density: Q of b is this^2 dt; default 2e-4 (MEMS bias "
                   "wandering a few 0.1 deg/s per hour)"),
      param_double("initial_bias_std", 1.0 * kDeg, "rad/s", 1e-9, 1.0,
                   "initial sigma of the bias error (after subtracting the still-period mean)"),
      param_double("initial_attitude_std", 0.05, "rad", 1e-9, 3.0,
                   "initial sigma of the attitude error after eq 13"),
      param_double("acc_noise", 0.5, "m/s^2", 1e-4, 100.0,
                   "sigma of the accelerometer (eq 2): sensor noise 0.03 plus model error "
                   "(lever arms, soft tissue, a1); the w_dot x r1 differentiator noise is added"),
      param_double("free_base_acc_noise", 3.0, "m/s^2", 0.0, 100.0,
                   "free base (a1 unknown): a1 is taken as zero and this sigma is added in "
                   "quadrature to acc_noise; default 3 m/s^2, trunk acceleration in walking"),
      ekf_acc_gate_param(),
      param_double("heading_noise", 0.05, "rad", 1e-6, 10.0,
                   "sigma of the magnetometer heading innovation (eq 14, horizontal part only); "
                   "default 0.05 rad (3 deg, indoor field disturbances)"),
      mag_norm_gate_param(),
      param_bool("use_magnetometer", true,
                 "use the heading from eq 14 (and eq 13 at start-up); false: heading drifts"),
      startup_bias_param(),
  };
}

Mekf::Mekf(const Params& params)
    : gyro_noise_(params.get_double("gyro_noise")),
      bias_noise_(params.get_double("gyro_bias_noise")),
      acc_noise_(params.get_double("acc_noise")),
      free_base_acc_noise_(params.get_double("free_base_acc_noise")),
      acc_gate_(params.get_double("acc_gate")),
      heading_noise_(params.get_double("heading_noise")),
      mag_norm_gate_(params.get_double("mag_norm_gate")),
      p0_att_(params.get_double("initial_attitude_std")),
      p0_bias_(params.get_double("initial_bias_std")),
      use_mag_(params.get_bool("use_magnetometer")),
      use_startup_bias_(params.get_bool("use_startup_bias")) {}

Quat Mekf::step_rotation(const Vec3& phi, Mat3* Rt, Mat3* Jr) {
  // One sine/cosine pair of the half angle gives exp(phi), R(phi)^T and Jr(phi).
  const double a = phi.norm();
  if (a < 1e-5) {
    const Quat dq = quat_exp(phi);
    *Rt = dq.toRotationMatrix().transpose();
    *Jr = right_jacobian_so3(phi);
    return dq;
  }
  const double sh = std::sin(0.5 * a), ch = std::cos(0.5 * a);
  const Quat dq(ch, sh / a * phi.x(), sh / a * phi.y(), sh / a * phi.z());
  *Rt = dq.toRotationMatrix().transpose();
  const double sa = 2.0 * sh * ch, ca = ch * ch - sh * sh;
  const Mat3 k = skew(phi);
  const double a2 = a * a;
  *Jr = Mat3::Identity() - (1.0 - ca) / a2 * k + (a - sa) / (a2 * a) * (k * k);
  return dq;
}

Mekf::ErrCov Mekf::error_transition(const Vec3& omega, double dt) {
  Mat3 Rt, Jr;
  step_rotation(omega * dt, &Rt, &Jr);
  ErrCov F = ErrCov::Identity();
  F.topLeftCorner<3, 3>() = Rt;
  F.topRightCorner<3, 3>() = -dt * Jr;
  return F;
}

Vec3 Mekf::accelerometer_model(const Quat& q, const Vec3& omega, const Vec3& omega_dot,
                               const Vec3& a1_earth, const Vec3& r1) {
  return rotate_inverse(q, a1_earth - gravity_earth()) +  // eqs 7, 11
         lever_arm_acceleration(omega, omega_dot, r1);    // eq 2
}

Mekf::AccJacobian Mekf::accelerometer_jacobian(const Quat& q, const Vec3& omega,
                                               const Vec3& a1_earth, const Vec3& r1) {
  AccJacobian H;
  const Vec3 u = rotate_inverse(q, a1_earth - gravity_earth());
  H.leftCols<3>() = skew(u);                            // (I - [dtheta]x) u = u + u x dtheta
  H.rightCols<3>() = -centripetal_jacobian(omega, r1);  // w = gyro - b
  return H;
}

bool Mekf::heading_error(const Quat& q, const Vec3& field_dir_segment, const Vec3& field_dir_earth,
                         double* psi, HeadingJacobian* jac) {
  const Mat3 R = q.toRotationMatrix();
  const Vec3 m = R * field_dir_segment;
  const Vec3& b = field_dir_earth;
  const double s = m.z() * b.x() - m.x() * b.z();  // (m x b) . Y
  const double c = m.x() * b.x() + m.z() * b.z();  // horizontal dot product
  const double mh2 = m.x() * m.x() + m.z() * m.z();
  const double bh2 = b.x() * b.x() + b.z() * b.z();
  if (mh2 < 0.01 * m.squaredNorm() || bh2 < 0.01 * b.squaredNorm()) return false;
  *psi = std::atan2(s, c);
  if (jac != nullptr) {
    const double d = s * s + c * c;
    const Eigen::Matrix<double, 1, 3> dpsi_dm((-c * b.z() - s * b.x()) / d, 0.0,
                                              (c * b.x() - s * b.z()) / d);
    jac->leftCols<3>() = dpsi_dm * (-R * skew(field_dir_segment));  // m(dtheta) = R (I+[dth]x) m_S
    jac->rightCols<3>().setZero();
  }
  return true;
}

void Mekf::initialise(const StillPeriod& still) {
  const Startup s = run_startup(still, use_mag_, use_startup_bias_, "mekf");
  q_ = s.q0;
  bias_.setZero();
  startup_bias_ = s.gyro_bias;
  field_earth_ = s.field_earth;
  field_norm_ = s.field_norm;
  field_dir_earth_ = all_finite(field_earth_) ? field_earth_.normalized() : Vec3::UnitX();
  P_.setZero();
  P_.diagonal().head<3>().setConstant(p0_att_ * p0_att_);
  P_.diagonal().tail<3>().setConstant(p0_bias_ * p0_bias_);
  have_last_gyr_ = false;
  last_gyr_.setZero();
  omega_dot_.setZero();
  omega_dot_var_ = 0.0;
  differentiator_.reset();
  initialised_ = true;
  estimate_ = SegmentEstimate{};
  estimate_.q = q_;
  estimate_.specific_force = still.acc;
  estimate_.diagnostics.covariance_trace = P_.trace();
}

void Mekf::scalar_update(const Eigen::Matrix<double, 1, kErr>& h, double innovation, double r,
                         Eigen::Matrix<double, kErr, 1>* dx) {
  const Eigen::Matrix<double, kErr, 1> b = P_ * h.transpose();
  const double s = h.dot(b) + r;
  if (!(s > 0.0)) return;
  const Eigen::Matrix<double, kErr, 1> k = b / s;
  *dx += k * (innovation - h.dot(*dx));  // linearised at the prior
  P_.noalias() -= k * b.transpose();
}

const SegmentEstimate& Mekf::step(const FilterInput& in) {
  if (!initialised_) throw UsageError("mekf: step() called before initialise()");
  const bool mag_active = use_mag_ && all_finite(field_earth_);
  const InputValidity v = check_input(in, mag_active);
  FilterDiagnostics& diag = estimate_.diagnostics;
  diag.flags = v.flags;
  if (!v.dt_ok) {
    differentiator_.reset();
    diag.innovation_norm = 0.0;
    return estimate_;
  }
  const double dt = in.dt;

  // Rate over the interval (trapezoid of the two bounding samples) and at this sample.
  Vec3 gyr = last_gyr_;
  Vec3 gyr_mid = last_gyr_;
  if (v.gyr_ok) {
    gyr = in.gyr - startup_bias_;
    gyr_mid = have_last_gyr_ ? Vec3(0.5 * (gyr + last_gyr_)) : gyr;
    Vec3 wd;
    if (differentiator_.update(gyr, dt, &wd)) {
      omega_dot_ = wd;
      omega_dot_var_ = gyro_noise_ * gyro_noise_ * differentiator_.noise_gain2();
    }
    last_gyr_ = gyr;
    have_last_gyr_ = true;
  } else {
    differentiator_.reset();  // w_dot held at its last value
  }

  // Predict: P <- F P F^T with F = [Phi, Psi; 0, I], by blocks.
  const Vec3 w_mid = gyr_mid - bias_;
  Mat3 Phi, Psi;
  const Quat dq = step_rotation(w_mid * dt, &Phi, &Psi);
  Psi *= -dt;
  q_ = (q_ * dq).normalized();
  {
    const Mat3 A = P_.topLeftCorner<3, 3>();
    const Mat3 B = P_.topRightCorner<3, 3>();
    const Mat3 C = P_.bottomRightCorner<3, 3>();
    const Mat3 U = Phi * A + Psi * B.transpose();
    const Mat3 V = Phi * B + Psi * C;
    P_.topLeftCorner<3, 3>() = U * Phi.transpose() + V * Psi.transpose();
    P_.topRightCorner<3, 3>() = V;
    P_.bottomLeftCorner<3, 3>() = V.transpose();
  }
  const double att_var = gyro_noise_ * dt * gyro_noise_ * dt * (v.gyr_ok ? 1.0 : 100.0);
  P_.diagonal().head<3>().array() += att_var;
  P_.diagonal().tail<3>().array() += bias_noise_ * bias_noise_ * dt;

  // Update.
  Eigen::Matrix<double, kErr, 1> dx = Eigen::Matrix<double, kErr, 1>::Zero();
  double innov2 = 0.0;
  const Vec3 w = gyr - bias_;
  const Vec3 a1 = (in.a1_known && all_finite(in.a1_earth)) ? in.a1_earth : Vec3::Zero();
  const Vec3 r1 = all_finite(in.r1) ? in.r1 : Vec3::Zero();
  if (v.acc_ok) {
    const Vec3 ya = in.acc - accelerometer_model(q_, w, omega_dot_, a1, r1);
    if (acc_gate_ > 0.0 && ya.norm() > acc_gate_) {
      diag.flags |= FilterFlag::kAccRejected;
    } else {
      const AccJacobian H = accelerometer_jacobian(q_, w, a1, r1);
      double r = acc_noise_ * acc_noise_ + r1.squaredNorm() * omega_dot_var_;
      if (!in.a1_known) r += free_base_acc_noise_ * free_base_acc_noise_;
      for (int i = 0; i < 3; ++i) scalar_update(H.row(i), ya[i], r, &dx);
      innov2 += ya.squaredNorm();
    }
  }
  if (v.mag_ok) {
    const double norm = in.mag.norm();
    double psi = 0.0;
    HeadingJacobian Hm;
    if ((mag_norm_gate_ > 0.0 && std::abs(norm / field_norm_ - 1.0) > mag_norm_gate_) ||
        !heading_error(q_, in.mag / norm, field_dir_earth_, &psi, &Hm)) {
      diag.flags |= FilterFlag::kMagRejected;
    } else {
      scalar_update(Hm, -psi, heading_noise_ * heading_noise_, &dx);  // z = 0, h = psi
      innov2 += psi * psi;
    }
  }

  // Inject the error and reset.
  const Vec3 dth = dx.head<3>();
  q_ = (q_ * quat_exp(dth)).normalized();
  bias_ += dx.tail<3>();
  if (dth.squaredNorm() > 0.0) {
    const Mat3 G = Mat3::Identity() - 0.5 * skew(dth);  // reset Jacobian (attitude block)
    const Mat3 A = P_.topLeftCorner<3, 3>();
    const Mat3 B = P_.topRightCorner<3, 3>();
    P_.topLeftCorner<3, 3>() = G * A * G.transpose();
    P_.topRightCorner<3, 3>() = G * B;
    P_.bottomLeftCorner<3, 3>() = P_.topRightCorner<3, 3>().transpose();
  }
  P_ = 0.5 * (P_ + P_.transpose()).eval();

  const Vec3 w_post = gyr - bias_;
  estimate_.q = q_;
  estimate_.omega = w_post;
  estimate_.omega_dot = omega_dot_;
  estimate_.specific_force =
      v.acc_ok ? in.acc : accelerometer_model(q_, w_post, omega_dot_, a1, r1);
  diag.innovation_norm = std::sqrt(innov2);
  diag.covariance_trace = P_.trace();
  return estimate_;
}

}  // namespace kinfuse::filters
