// QuatRateEkf's Smoothable capability (kinfuse/smoothing.hpp): the start of a time-reversed pass.
#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_filters/quat_rate_ekf.hpp"

namespace kinfuse::filters {

Mat3 QuatRateEkf::smoothing_covariance() const {
  return orientation_covariance();
}

StillPeriod QuatRateEkf::reversed_start() const {
  if (!initialised_) throw UsageError("model_ekf: reversed_start() called before initialise()");
  const Quat q = to_quat(x_.segment<4>(kQuat)).normalized();
  StillPeriod p;
  p.q0 = q;
  p.acc = rotate_inverse(q, -gravity_earth());
  if (settings_.use_mag && all_finite(field_earth_)) p.mag = rotate_inverse(q, field_earth_);
  p.gyr = -gyro_bias_;
  p.duration = 1.0;
  return p;
}

bool QuatRateEkf::continue_reversed(const Filter& forward) {
  const auto* f = dynamic_cast<const QuatRateEkf*>(&forward);
  if (f == nullptr || f->model_ != model_ || !f->initialised_ || !initialised_) return false;
  // Time reversal flips the sign of S_w (and of q_dot, which the projection recomputes); S_w_dot
  // and every orientation keep theirs.
  x_.segment<3>(kOmega) = -f->x_.segment<3>(kOmega);
  x_.segment<3>(kOmegaDot) = f->x_.segment<3>(kOmegaDot);
  gyro_bias_ = -f->gyro_bias_;
  rest_.reset(gyro_bias_);
  model_acc_mean_ = f->model_acc_mean_;
  heading_free_ = f->heading_free_;
  P_core_ = f->P_core_;
  P_core_.block<3, kCore - 3>(kOmega, 3) *= -1.0;
  P_core_.block<kCore - 3, 3>(3, kOmega) *= -1.0;
  project_in_place();
  estimate_.q = to_quat(x_.segment<4>(kQuat));
  estimate_.omega = x_.segment<3>(kOmega);
  P_stale_ = true;
  return true;
}

}  // namespace kinfuse::filters
