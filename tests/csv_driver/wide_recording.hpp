// A recording text with a very wide header, for the csv driver's scale test and its benchmark
// (bench/csv): `imus` IMUs of six columns each (gyroscope rad/s, accelerometer m/s^2) and one
// unrecognised column per IMU, 7 * imus + 1 columns in all, then one row of zeros.
#pragma once

#include <string>

namespace kinfuse::csv::testing {

/// The header line and one data row of a recording of `imus` IMUs (7 * imus + 1 columns).
inline std::string wide_recording_text(long imus) {
  std::string header = "t_s", row = "0";
  for (long i = 0; i < imus; ++i) {
    // Appended piecewise: g++ 12 -O3 misfires -Wrestrict on "literal" + std::string.
    const std::string n = std::to_string(i);
    for (const char* q : {"gyr", "acc"}) {
      for (const char* a : {"x", "y", "z"}) {
        header.append(",s").append(n).append("_").append(q).append("_").append(a);
        header.append(q[0] == 'g' ? "_rad_s" : "_m_s2");
        row.append(",0");
      }
    }
    header.append(",extra").append(n);
    row.append(",0");
  }
  return header + "\n" + row + "\n";
}

}  // namespace kinfuse::csv::testing
