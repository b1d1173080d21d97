// Running the `kinfuse` binary from hardening tests: a command line through the shell, its exit
// status, stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace kinfuse::hardening {

namespace fs = std::filesystem;

struct CliResult {
  int exit_code = -1;  ///< the exit status, or -1 if killed by a signal
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs `kinfuse ARGS` (ARGS already shell-quoted) with stdout/stderr into files of `dir`.
inline CliResult run_kinfuse(const std::string& args, const fs::path& dir,
                             const std::string& stdout_to = "") {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string("\"") + KINFUSE_BINARY + "\" " + args + " > \"" +
                          (stdout_to.empty() ? out.string() : stdout_to) + "\" 2> \"" +
                          err.string() + "\"";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = stdout_to.empty() ? slurp(out) : std::string();
  r.err = slurp(err);
  return r;
}

inline std::string q(const fs::path& p) {
  return "\"" + p.string() + "\"";
}

/// A single-IMU recording (columns imu_*), 100 Hz, rotating about segment z at `rate` rad/s with
/// gravity on y; `edit(row, fields)` may change a row.
inline fs::path write_imu_recording(
    const fs::path& path, int rows, double rate,
    const std::function<void(int, std::vector<std::string>&)>& edit) {
  std::ofstream f(path);
  f << "t_s,imu_gyr_x_rad_s,imu_gyr_y_rad_s,imu_gyr_z_rad_s,imu_acc_x_m_s2,imu_acc_y_m_s2,"
       "imu_acc_z_m_s2,imu_mag_x_uT,imu_mag_y_uT,imu_mag_z_uT\n";
  for (int i = 0; i < rows; ++i) {
    const double t = 0.01 * i;
    const double ang = t < 1.0 ? 0.0 : rate * (t - 1.0);
    std::ostringstream s;
    s.precision(12);
    std::vector<std::string> v;
    auto num = [&](double x) {
      std::ostringstream o;
      o.precision(12);
      o << x;
      return o.str();
    };
    v.push_back(num(t));
    v.push_back("0");
    v.push_back(num(t < 1.0 ? 0.0 : rate));
    v.push_back("0");
    v.push_back("0");
    v.push_back("9.81");
    v.push_back("0");
    // A horizontal field of 20 uT with a downward part, turning with the sensor about y (up).
    v.push_back(num(20.0 * std::cos(ang)));
    v.push_back("-40");
    v.push_back(num(20.0 * std::sin(ang)));
    if (edit) edit(i, v);
    for (std::size_t k = 0; k < v.size(); ++k) f << (k ? "," : "") << v[k];
    f << "\n";
  }
  return path;
}

/// The rows of a CSV file as fields (header included).
inline std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream s(line);
    for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace kinfuse::hardening
