// Which parts of one FilterInput are usable: the per-sensor finiteness checks every filter runs
// before it computes anything.
#pragma once

#include <cmath>
#include <cstdint>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_filters/quaternion_algebra.hpp"

namespace kinfuse::filters {

/// Which parts of one FilterInput are usable (finite), as FilterFlags.
struct InputValidity {
  bool dt_ok = false;   ///< dt positive and finite
  bool gyr_ok = false;  ///< gyroscope sample finite
  bool acc_ok = false;  ///< accelerometer sample, a1 and r1 finite
  bool mag_ok = false;  ///< magnetometer sample finite and non-zero
  FilterFlags flags;    ///< kBadTimeStep / kGyrMissing / kAccMissing / kMagMissing
};

/// Checks one input; `want_mag` false marks the magnetometer as not used (kMagMissing not set).
InputValidity check_input(const FilterInput& in, bool want_mag);

}  // namespace kinfuse::filters
