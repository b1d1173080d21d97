// The start-up of eqs 12-13 from the initial still period, shared by every filter, and the
// declaration of its `use_startup_bias` parameter.
#pragma once

#include <cmath>
#include <cstdint>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_filters/quaternion_algebra.hpp"

namespace kinfuse::filters {

/// What start-up (eqs 12-13) yields.
struct Startup {
  Quat q0 = Quat::Identity();                      ///< E_q(0), segment to Earth
  Vec3 field_earth{kMissing, kMissing, kMissing};  ///< E_B (eq 12), NaN when not used
  double field_norm = kMissing;   ///< |S_B(0)|, the reference of the field-norm gate
  Vec3 gyro_bias = Vec3::Zero();  ///< still-period mean rate (subtracted when enabled)
};

/// Eqs 12-13 from the still period: E_q(0) is still.q0 when set, otherwise eq 13 (gravity-only
/// variant when the magnetometer is not used or its mean is missing); E_B = q(0) S_B(0) q(0)*.
/// Throws DataError naming `owner` when the accelerometer mean is not finite and non-zero, or
/// when the field mean is parallel to it.
Startup run_startup(const StillPeriod& still, bool use_magnetometer, bool use_gyro_bias,
                    const char* owner);

/// The declaration of `use_startup_bias` (whether run_startup's still-period gyro mean is
/// subtracted from S_w), shared by every filter.
ParamSpec startup_bias_param();

}  // namespace kinfuse::filters
