// Per-sensor input checks (see input_validity.hpp).
#include "kinfuse_filters/input_validity.hpp"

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

}  // namespace kinfuse::filters
