// The start-up of eqs 12-13 (see startup.hpp).
#include "kinfuse_filters/startup.hpp"

#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse/params.hpp"

namespace kinfuse::filters {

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

ParamSpec startup_bias_param() {
  return param_bool("use_startup_bias", true,
                    "subtract the still-period mean gyro rate (StillPeriod::gyr) from S_w");
}

}  // namespace kinfuse::filters
