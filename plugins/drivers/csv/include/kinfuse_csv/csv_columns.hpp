// Column names of the wide recording CSV (docs/data-format.md in ../shared):
// `<source>_<quantity>_<axis>_<unit>`, parsed from the right so that sources may contain
// underscores (`r_foot`, `seg2nr`).
#pragma once

#include <string>
#include <string_view>

namespace kinfuse::csv {

/// What a column holds.
enum class Quantity {
  kTime,      ///< the time column (`t_s` by default), s
  kGyr,       ///< `<src>_gyr_<x|y|z>_<rad_s|deg_s>`, angular rate, converted to rad/s
  kAcc,       ///< `<src>_acc_<x|y|z>_<m_s2|g>`, specific force, converted to m/s^2
  kMag,       ///< `<src>_mag_<x|y|z>_<uT|nT|gauss|au>`, field, converted to uT (au kept)
  kImuNew,    ///< `<src>_imu_new`, 1 = fresh IMU sample in this row, 0 = repeat
  kForce,     ///< `<src>_force_n`, insole vertical force, N
  kCop,       ///< `<src>_cop_<x|y|z>_m`, insole centre of pressure, foot frame, m
  kRefQ,      ///< `<src>_ref_q<w|x|y|z>`, reference orientation, scalar first
  kRefPos,    ///< `<src>_ref_pos_<x|y|z>_m`, reference position, m (a reference scalar)
  kRefAngle,  ///< `<src>_ref_angle_<axis>_<deg|rad>`, reference joint angle, converted to rad
  kOther,     ///< anything else (e.g. BROAD's `movement`): a reference scalar, value unchanged
};

/// One parsed column name.
struct ColumnName {
  Quantity quantity = Quantity::kOther;
  std::string source;  ///< sensor / segment / joint name (empty for kTime and kOther)
  int axis = -1;       ///< 0, 1, 2 for x, y, z; for kRefQ 0..3 for w, x, y, z; else -1
  std::string unit;    ///< unit as written ("" where the quantity has none)
  double scale = 1.0;  ///< factor to SI (deg_s -> rad/s: pi/180, g -> 9.80665, nT -> 1e-3 ...)
};

/// Parses one header cell. `time_column` is the name of the time column; `where` ("file:1")
/// prefixes error messages. Throws DataError naming the column for a recognised quantity with
/// an unknown unit, an invalid axis or a missing unit.
ColumnName parse_column_name(std::string_view name, std::string_view time_column,
                             std::string_view where);

/// "gyr", "acc", ... (the quantity token as written in column names).
const char* to_string(Quantity quantity);

}  // namespace kinfuse::csv
