#include "kinfuse_filters/common.hpp"

#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse/params.hpp"

namespace kinfuse::filters {

InputValidity check_input(const FilterInput& in, bool want_mag) {
  InputValidity v;
  v.dt_ok = std::isfinite(in.dt) && in.dt > 0.0;
  if (!v.dt_ok) v.flags |= FilterFlag::kBadTimeStep;
  v.gyr_ok = all_finite(in.gyr);
  if (!v.gyr_ok) v.flags |= FilterFlag::kGyrMissing;
  v.acc_ok = all_finite(in.acc) && all_finite(in.r1) && (!in.a1_known || all_finite(in.a1_earth));
  if (!v.acc_ok) v.flags |= FilterFlag::kAccMissing;
  if (want_mag) {
    v.mag_ok = all_finite(in.mag) && in.mag.squaredNorm() > 0.0;
    if (!v.mag_ok) v.flags |= FilterFlag::kMagMissing;
  }
  return v;
}

Startup run_startup(const StillPeriod& still, bool use_magnetometer, bool use_gyro_bias,
                    const char* owner) {
  if (!all_finite(still.acc) || still.acc.norm() < 1e-6) {
    throw DataError(std::string(owner) +
                    ": start-up (eq 13) needs a finite, non-zero mean accelerometer sample over "
                    "the still period");
  }
  Startup s;
  const bool have_mag = use_magnetometer && all_finite(still.mag) && still.mag.norm() > 0.0;
  if (still.q0.has_value()) {
    s.q0 = still.q0->normalized();
  } else if (have_mag) {
    if (still.mag.normalized().cross(still.acc.normalized()).norm() < 1e-3) {
      throw DataError(std::string(owner) +
                      ": start-up (eq 13): the mean magnetic field is parallel to gravity");
    }
    s.q0 = startup_orientation(still.acc, still.mag);  // eq 13
  } else {
    s.q0 = startup_orientation_gravity_only(still.acc);
  }
  if (have_mag) {
    s.field_earth = rotate(s.q0, still.mag);  // eq 12
    s.field_norm = still.mag.norm();
  }
  if (use_gyro_bias && all_finite(still.gyr)) s.gyro_bias = still.gyr;
  return s;
}

double twist_angle(const Quat& q, const Vec3& axis) {
  const double p = q.vec().dot(axis);
  double a = 2.0 * std::atan2(p, q.w());
  if (a > M_PI) a -= 2.0 * M_PI;
  if (a < -M_PI) a += 2.0 * M_PI;
  return a;
}

ParamSpec startup_bias_param() {
  return param_bool("use_startup_bias", true,
                    "subtract the still-period mean gyro rate (StillPeriod::gyr) from S_w");
}

ParamSpec mag_norm_gate_param() {
  return param_double("mag_norm_gate", 0.15, "1", 0.0, 10.0,
                      "reject the magnetometer when |S_B|/|S_B(0)| - 1 exceeds this; 0 = off");
}

ParamSpec ekf_acc_gate_param() {
  return param_double("acc_gate", 15.0, "m/s^2", 0.0, 1e4,
                      "reject the accelerometer when |z_a - h_a| exceeds this (impacts); 0 = off");
}

}  // namespace kinfuse::filters
