// The input check (core/include/kinfuse_core/eval/input_check.hpp) through the command line: a
// simulated walk with one mistake applied (a column rewritten, renamed or swapped, the time
// column changed, a description from elsewhere), run by `kinfuse run`, `kinfuse calibrate` and
// `kinfuse compare`; each mistake gives a warning naming the cause, the source or segment and the
// evidence. The same for the sign of one sensor axis flipped (a walk's gyroscope and magnetometer
// axes, a shank's, thigh's or foot's horizontal accelerometer axes; every axis of an IMU turning
// slowly, where the accelerometer shows gravity) and for the unit and time checks without a
// magnetometer. The clean walks, the shipped configs and the real
// recordings of ../shared/data (with and without their magnetometer columns) give none.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"

namespace kinfuse::hardening {
namespace {

const fs::path kSource = KINFUSE_SOURCE_DIR;
const fs::path kShared = KINFUSE_SHARED_DIR;

/// A recording as numbers (NaN for empty cells), to rewrite one column and write it back.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;

  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  /// Every column whose name starts with `prefix`.
  std::vector<int> cols(const std::string& prefix) const {
    std::vector<int> out;
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i].rfind(prefix, 0) == 0) out.push_back(static_cast<int>(i));
    EXPECT_FALSE(out.empty()) << "no column " << prefix << "*";
    return out;
  }
  void scale(const std::string& prefix, double factor) {
    for (int c : cols(prefix))
      for (auto& r : rows) r[static_cast<std::size_t>(c)] *= factor;
  }
  void rename(const std::string& from, const std::string& to) {
    for (auto& h : header)
      if (h.rfind(from, 0) == 0) h = to + h.substr(from.size());
  }
  /// Removes every column whose name contains `part`.
  void drop(const std::string& part) {
    std::vector<bool> keep(header.size());
    for (std::size_t i = 0; i < header.size(); ++i)
      keep[i] = header[i].find(part) == std::string::npos;
    auto prune = [&](auto& v) {
      std::size_t k = 0;
      for (std::size_t i = 0; i < v.size(); ++i)
        if (keep[i]) v[k++] = v[i];
      v.resize(k);
    };
    prune(header);
    for (auto& r : rows) prune(r);
  }
};

/// IMUs turning slowly and smoothly (three sinusoids per gyroscope axis, 0.15-0.5 Hz, up to about
/// 1.5 rad/s) after 2 s standing still, 100 Hz for 60 s, with small noise: the accelerometer
/// reads gravity (little linear acceleration), the magnetometer a fixed field. Columns
/// <source>_{gyr,acc[,mag]}_*; each source turns its own way.
Table slow_motion(const std::vector<std::string>& sources, bool with_mag) {
  Table t;
  t.header.push_back("t_s");
  const int n = 6000;
  t.rows.assign(n, std::vector<double>(1, 0.0));
  for (int i = 0; i < n; ++i) t.rows[static_cast<std::size_t>(i)][0] = i * 0.01;
  unsigned seed = 7;
  auto uniform = [&seed](double lo, double hi) {
    seed = seed * 1103515245u + 12345u;
    return lo + (hi - lo) * static_cast<double>((seed >> 8) & 0xffff) / 65535.0;
  };
  auto noise = [&uniform](double sd) { return sd * 1.7320508 * uniform(-1.0, 1.0); };
  for (const std::string& s : sources) {
    for (const char* q : {"gyr", "acc", "mag"}) {
      if (!with_mag && q[0] == 'm') continue;
      const char* unit = q[0] == 'g' ? "rad_s" : q[0] == 'a' ? "m_s2" : "uT";
      for (const char* a : {"x", "y", "z"}) t.header.push_back(s + "_" + q + "_" + a + "_" + unit);
    }
    double f[3][3], ph[3][3], amp[3][3];
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < 3; ++j)
        f[a][j] = uniform(0.15, 0.5), ph[a][j] = uniform(0.0, 6.28), amp[a][j] = uniform(0.2, 0.5);
    double qw = 1, qx = 0, qy = 0, qz = 0;  // sensor -> world
    for (int i = 0; i < n; ++i) {
      const double ti = i * 0.01, env = std::clamp(ti - 2.0, 0.0, 1.0);
      double w[3];
      for (int a = 0; a < 3; ++a) {
        w[a] = 0.0;
        for (int j = 0; j < 3; ++j)
          w[a] += env * amp[a][j] * std::sin(2 * M_PI * f[a][j] * ti + ph[a][j]);
      }
      // R^T v for the world's gravity reaction (Y up) and field.
      auto to_sensor = [&](double vx, double vy, double vz, double out[3]) {
        const double r[3][3] = {
            {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)},
            {2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)},
            {2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)}};
        for (int a = 0; a < 3; ++a) out[a] = r[0][a] * vx + r[1][a] * vy + r[2][a] * vz;
      };
      double acc[3], mag[3];
      to_sensor(0.0, 9.81, 0.0, acc);
      to_sensor(20.0, -40.0, 5.0, mag);
      auto& row = t.rows[static_cast<std::size_t>(i)];
      for (int a = 0; a < 3; ++a) row.push_back(w[a] + noise(0.005));
      for (int a = 0; a < 3; ++a) row.push_back(acc[a] + noise(0.03));
      if (with_mag)
        for (int a = 0; a < 3; ++a) row.push_back(mag[a] + noise(0.3));
      // q <- q * exp(w dt / 2)
      const double th = 0.01 * std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      if (th > 0.0) {
        const double c = std::cos(th / 2), k = std::sin(th / 2) / th * 0.01;
        const double dx = k * w[0], dy = k * w[1], dz = k * w[2];
        const double nw = qw * c - qx * dx - qy * dy - qz * dz;
        const double nx = qw * dx + qx * c + qy * dz - qz * dy;
        const double ny = qw * dy - qx * dz + qy * c + qz * dx;
        const double nz = qw * dz + qx * dy - qy * dx + qz * c;
        const double norm = std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
        qw = nw / norm, qx = nx / norm, qy = ny / norm, qz = nz / norm;
      }
    }
  }
  return t;
}

Table read_table(const fs::path& p) {
  Table t;
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::istringstream h(line);
  for (std::string c; std::getline(h, c, ',');) t.header.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> row;
    row.reserve(t.header.size());
    const char* s = line.c_str();
    while (true) {
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      row.push_back(end == s ? NAN : v);
      s = end;
      while (*s && *s != ',') ++s;
      if (!*s) break;
      ++s;
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

void write_table(const Table& t, const fs::path& p) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  ASSERT_NE(f, nullptr);
  for (std::size_t i = 0; i < t.header.size(); ++i)
    std::fprintf(f, "%s%s", i ? "," : "", t.header[i].c_str());
  std::fputc('\n', f);
  for (const auto& r : t.rows) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (i) std::fputc(',', f);
      if (std::isnan(r[i]))
        std::fputs("nan", f);
      else
        std::fprintf(f, "%.10g", r[i]);
    }
    std::fputc('\n', f);
  }
  std::fclose(f);
}

class InputCheckCli : public ::testing::Test {
 protected:
  // One folder per process: CTest runs each test as its own process, several at once.
  static fs::path dir() {
    return fs::temp_directory_path() / ("kinfuse_input_check_" + std::to_string(::getpid()));
  }
  static fs::path walk() { return dir() / "treadmill_4kmh_seed3.csv"; }
  static fs::path description() { return dir() / "treadmill_4kmh_seed3_description.yaml"; }
  static fs::path config() { return kSource / "configs/lower_body_7.yaml"; }

  static void SetUpTestSuite() {
    fs::remove_all(dir());
    fs::create_directories(dir());
    const CliResult r = run_kinfuse(
        "simulate --condition treadmill --minutes 1.5 --seed 3 --out " + q(dir()) + " --quiet",
        dir());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(fs::exists(walk()));
  }
  static void TearDownTestSuite() { fs::remove_all(dir()); }

  /// The walk with `edit` applied, written as NAME.csv beside it.
  fs::path mistake(const std::string& name, const std::function<void(Table&)>& edit) {
    Table t = read_table(walk());
    edit(t);
    const fs::path p = dir() / (name + ".csv");
    write_table(t, p);
    return p;
  }

  /// `kinfuse run` on `recording` with the walk's description (or `desc`); its stderr.
  std::string run(const fs::path& recording, const std::string& extra = "",
                  const fs::path& desc = {}) {
    const fs::path out = dir() / "out" / recording.stem();
    const CliResult r = run_kinfuse(
        "run --quiet --config " + q(config()) + " --recording " + q(recording) + " --description " +
            q(desc.empty() ? description() : desc) + " --out " + q(out) + " " + extra,
        dir());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.err;
  }
};

bool has(const std::string& err, const std::string& what) {
  return err.find(what) != std::string::npos;
}

/// Words of every input-check warning (not those of the joint-angle plausibility check).
const std::vector<const char*> kInputCauses = {"looks like",
                                               "time column",
                                               "sign is flipped",
                                               "is flipped, the IMU's axes",
                                               "mounted upside down",
                                               "standing gravity",
                                               "look swapped",
                                               "both read",
                                               "carr",
                                               "insoles weigh",
                                               "calibrated on another",
                                               "point against each other"};

/// The first input-check warning in `err`, or empty.
std::string input_warning(const std::string& err) {
  std::istringstream in(err);
  for (std::string line; std::getline(in, line);)
    for (const char* cause : kInputCauses)
      if (line.find("warning") != std::string::npos && has(line, cause)) return line;
  return {};
}

TEST_F(InputCheckCli, CleanWalkGivesNoWarning) {
  const std::string err = run(walk());
  EXPECT_EQ(err.find("warning"), std::string::npos) << err;
}

TEST_F(InputCheckCli, AccelerometerInGUnderMetresPerSecondSquaredIsNamed) {
  const std::string err =
      run(mistake("acc_in_g", [](Table& t) { t.scale("r_shank_acc_", 1.0 / 9.81); }));
  EXPECT_TRUE(has(err, "IMU 'r_shank': standing |acc| 0.99 (r_shank_acc_*)")) << err;
  EXPECT_TRUE(has(err, "looks like g, not m/s^2")) << err;
}

TEST_F(InputCheckCli, RadiansPerSecondUnderADegreesHeaderAreNamed) {
  const std::string err = run(mistake("rad_under_deg", [](Table& t) {
    t.rename("r_thigh_gyr_x_rad_s", "r_thigh_gyr_x_deg_s");
    t.rename("r_thigh_gyr_y_rad_s", "r_thigh_gyr_y_deg_s");
    t.rename("r_thigh_gyr_z_rad_s", "r_thigh_gyr_z_deg_s");
  }));
  EXPECT_TRUE(has(err, "IMU 'r_thigh' (r_thigh_gyr_*)")) << err;
  EXPECT_TRUE(has(err, "rad/s read as deg/s")) << err;
}

TEST_F(InputCheckCli, DegreesPerSecondUnderARadiansHeaderAreNamed) {
  const std::string err =
      run(mistake("deg_under_rad", [](Table& t) { t.scale("l_shank_gyr_", 180.0 / M_PI); }));
  EXPECT_TRUE(has(err, "IMU 'l_shank' (l_shank_gyr_*)")) << err;
  EXPECT_TRUE(has(err, "deg/s read as rad/s")) << err;
}

TEST_F(InputCheckCli, TimeColumnAtAnotherRateIsNamed) {
  const std::string err = run(mistake("time_rate", [](Table& t) {
    for (auto& r : t.rows) r[0] *= 1.2;  // 100 Hz data stamped as 83.3 Hz
  }));
  EXPECT_TRUE(has(err, "the time column runs at another rate than the data")) << err;
}

TEST_F(InputCheckCli, TimeColumnInMillisecondsIsNamed) {
  const std::string err = run(mistake("time_ms", [](Table& t) {
    for (auto& r : t.rows) r[0] *= 1000.0;
  }));
  EXPECT_TRUE(has(err, "the time column's median step is")) << err;
  EXPECT_TRUE(has(err, "it looks like milliseconds")) << err;
}

TEST_F(InputCheckCli, InsoleForceInKilogramsForceIsNamedNotAsAnotherSubject) {
  const std::string err = run(mistake("kgf", [](Table& t) {
    t.scale("r_insole_force", 1.0 / 9.81);
    t.scale("l_insole_force", 1.0 / 9.81);
  }));
  EXPECT_TRUE(has(err, "the forces look like kilograms-force, not newtons")) << err;
  EXPECT_FALSE(has(err, "the description is another subject's")) << err;
}

TEST_F(InputCheckCli, CentreOfPressureInMillimetresIsNamed) {
  const std::string err = run(mistake("cop_mm", [](Table& t) { t.scale("l_insole_cop", 1000.0); }));
  EXPECT_TRUE(has(err, "insole 'l_insole' (l_insole_cop_*): its centre of pressure lies")) << err;
  EXPECT_TRUE(has(err, "looks like millimetres, not metres")) << err;
  EXPECT_FALSE(has(err, "insole 'r_insole' (r_insole_cop_*)")) << err;
}

TEST_F(InputCheckCli, GapOfAnHourIsNamed) {
  const std::string err = run(mistake("gap", [](Table& t) {
    for (std::size_t i = t.rows.size() / 2; i < t.rows.size(); ++i) t.rows[i][0] += 3600.0;
  }));
  EXPECT_TRUE(has(err, "the time column jumps by 3600.0 s (1.0 h)")) << err;
}

TEST_F(InputCheckCli, FlippedAccelerometerSignIsNamed) {
  // The axis that carries gravity standing (calibrate then picked a 170 deg mounting).
  const std::string err =
      run(mistake("acc_flip", [](Table& t) { t.scale("r_shank_acc_y_", -1.0); }));
  EXPECT_TRUE(has(err, "segment 'r_shank'")) << err;
  EXPECT_TRUE(has(err, "while its gyroscope turns with its neighbours as its q_si says")) << err;
  EXPECT_TRUE(has(err, "its accelerometer's sign is flipped (r_shank_acc_y")) << err;
  EXPECT_FALSE(has(err, "the IMU is mounted upside down")) << err;
}

TEST_F(InputCheckCli, UpsideDownShankIsNamed) {
  // The IMU turned 180 deg about its x axis: y and z of every vector negated.
  const std::string err = run(mistake("upside_down", [](Table& t) {
    for (const char* q : {"gyr", "acc", "mag"})
      for (const char* a : {"y", "z"}) t.scale(std::string("l_shank_") + q + "_" + a + "_", -1.0);
  }));
  EXPECT_TRUE(has(err, "segment 'l_shank'")) << err;
  EXPECT_TRUE(has(err, "the IMU is mounted upside down against its q_si")) << err;
  EXPECT_FALSE(has(err, "proximal and distal swapped")) << err;
}

TEST_F(InputCheckCli, AnotherSubjectsMountingIsNamed) {
  // The mounting of another session: the r_thigh IMU tilted 60 deg about z.
  const std::string err = run(walk(), "--set 'r_thigh.model_params.q_si=[0.866025, 0, 0, 0.5]'");
  EXPECT_TRUE(has(err, "segment 'r_thigh'")) << err;
  EXPECT_TRUE(has(err, "from the segment's vertical (Y) under its q_si")) << err;
  EXPECT_TRUE(has(err, "another subject or session")) << err;
}

TEST_F(InputCheckCli, ThighsSwappedBetweenSidesAreNamed) {
  const std::string err = run(mistake("thighs_swapped", [](Table& t) {
    t.rename("r_thigh_", "tmp_thigh_");
    t.rename("l_thigh_", "r_thigh_");
    t.rename("tmp_thigh_", "l_thigh_");
  }));
  EXPECT_TRUE(has(err, "the thighs' IMUs look swapped between left and right")) << err;
}

TEST_F(InputCheckCli, InsolesSwappedBetweenFeetAreNamed) {
  const std::string err = run(mistake("insoles_swapped", [](Table& t) {
    t.rename("r_insole_", "tmp_insole_");
    t.rename("l_insole_", "r_insole_");
    t.rename("tmp_insole_", "l_insole_");
  }));
  EXPECT_TRUE(has(err, "look swapped between the feet")) << err;
}

TEST_F(InputCheckCli, SameImuOnTwoSegmentsIsNamed) {
  const std::string err = run(walk(), "--set l_thigh.imu=r_thigh");
  EXPECT_TRUE(has(err, "segments 'r_thigh'")) << err;
  EXPECT_TRUE(has(err, "'l_thigh'")) << err;
  EXPECT_TRUE(has(err, "both read IMU 'r_thigh'")) << err;
}

TEST_F(InputCheckCli, ToeOffWithoutInsoleDataIsNamed) {
  const std::string err = run(mistake("no_force", [](Table& t) {
    for (int c : t.cols("r_insole_force"))
      for (auto& r : t.rows) r[static_cast<std::size_t>(c)] = NAN;
    for (int c : t.cols("l_insole_force"))
      for (auto& r : t.rows) r[static_cast<std::size_t>(c)] = NAN;
  }));
  EXPECT_TRUE(has(err, "switching policy 'toe_off' follows the insoles' load")) << err;
  EXPECT_TRUE(has(err, "r_insole (r_foot), l_insole (l_foot) carry no force")) << err;
}

TEST_F(InputCheckCli, BodyMassOfAnotherSubjectIsNamed) {
  // The description of another subject: 110 kg.
  std::string text = slurp(description());
  const std::size_t at = text.find("mass_kg: ");
  ASSERT_NE(at, std::string::npos) << text;
  const std::size_t end = text.find_first_of(",}\n", at);
  text.replace(at, end - at, "mass_kg: 110");
  std::ofstream(dir() / "heavier.yaml") << text;
  const std::string err = run(walk(), "", dir() / "heavier.yaml");
  EXPECT_TRUE(has(err, "body: mass 110.0 kg in the description, but the insoles weigh 7")) << err;
  EXPECT_TRUE(has(err, "kg standing (r_insole + l_insole)")) << err;
}

TEST_F(InputCheckCli, CalibrationOfAnotherRecordingIsNamedAndItsOwnIsNot) {
  const fs::path cal = dir() / "cal.yaml";
  const CliResult c =
      run_kinfuse("calibrate --quiet --config " + q(config()) + " --recording " + q(walk()) +
                      " --description " + q(description()) + " --out " + q(cal),
                  dir());
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_TRUE(has(slurp(cal), "# recorded_from: samples=9001 t0_s=0.000000 duration_s=90.000000"))
      << slurp(cal);
  EXPECT_FALSE(has(run(walk(), "", cal), "calibrated on another recording"));
  // The same walk with one sample changed: same length, another checksum.
  const fs::path other = mistake("one_sample", [](Table& t) { t.rows[500][1] += 0.01; });
  const std::string err = run(other, "", cal);
  EXPECT_TRUE(has(err, "cal.yaml was calibrated on another recording than")) << err;
  EXPECT_TRUE(has(err, "the same length, other samples")) << err;
  const fs::path shorter =
      mistake("shorter", [](Table& t) { t.rows.resize(t.rows.size() - 1000); });
  EXPECT_TRUE(has(run(shorter, "", cal), "9001 samples there, 8001 here"));
}

TEST_F(InputCheckCli, CalibrateNamesTheUnitMistake) {
  // deg/s under rad_s made calibrate say only "no still period".
  const fs::path rec = mistake("cal_deg_under_rad", [](Table& t) {
    for (const char* s : {"r_foot", "r_shank", "r_thigh", "hat", "l_thigh", "l_shank", "l_foot"})
      t.scale(std::string(s) + "_gyr_", 180.0 / M_PI);
  });
  const CliResult c =
      run_kinfuse("calibrate --quiet --config " + q(config()) + " --recording " + q(rec) +
                      " --description " + q(description()) + " --out " + q(dir() / "cal_bad.yaml"),
                  dir());
  EXPECT_TRUE(has(c.err, "kinfuse calibrate: warning: IMU 'r_foot' (r_foot_gyr_*)")) << c.err;
  EXPECT_TRUE(has(c.err, "deg/s read as rad/s")) << c.err;
}

TEST_F(InputCheckCli, CompareNamesTheMistake) {
  const fs::path rec = mistake("cmp_acc_in_g", [](Table& t) { t.scale("hat_acc_", 1.0 / 9.81); });
  fs::copy_file(description(), dir() / "cmp_acc_in_g_description.yaml",
                fs::copy_options::overwrite_existing);
  const CliResult c = run_kinfuse("compare --variant ekf=" + config().string() + " --recording " +
                                      q(rec) + " --no-report --out " + q(dir() / "cmp"),
                                  dir());
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_TRUE(has(c.err, "warning: cmp_acc_in_g x ekf: IMU 'hat': standing |acc|")) << c.err;
  EXPECT_TRUE(has(c.err, "looks like g, not m/s^2")) << c.err;
}

TEST_F(InputCheckCli, CompareWarningsNameTheRecordingFile) {
  const fs::path rec = mistake("cmp_gap", [](Table& t) {
    for (std::size_t i = t.rows.size() / 2; i < t.rows.size(); ++i) t.rows[i][0] += 3600.0;
  });
  const CliResult c = run_kinfuse("compare --variant ekf=" + config().string() + " --recording " +
                                      q(rec) + ",description=" + description().string() +
                                      " --no-report --out " + q(dir() / "cmp_gap_out"),
                                  dir());
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_TRUE(
      has(c.err, "warning: cmp_gap x ekf: " + rec.string() + ": the time column jumps by 3600.0 s"))
      << c.err;
  EXPECT_FALSE(has(c.err, "the recording:")) << c.err;
}

// One axis of one sensor with its sign flipped (a left-handed IMU): the gyroscope's prediction of
// how the measured field direction turns names the gyroscope or magnetometer column in a walk.
TEST_F(InputCheckCli, FlippedGyroscopeOrMagnetometerAxisOfAWalkIsNamed) {
  for (const std::string column : {"r_shank_gyr_x", "l_thigh_gyr_z", "hat_gyr_y", "r_foot_mag_y",
                                   "l_shank_mag_z", "hat_mag_x"}) {
    const std::string err =
        run(mistake("flip_" + column, [&](Table& t) { t.scale(column, -1.0); }));
    const std::string segment = column.substr(0, column.size() - 6);  // less "_gyr_x"
    EXPECT_TRUE(has(err, "IMU '" + segment + "' (" + column + "_*): the sign of " + column +
                             " is flipped, the IMU's axes no longer form a right-handed frame"))
        << column << ": " << err;
    EXPECT_TRUE(has(err, "segment '" + segment + "'")) << err;
    EXPECT_TRUE(has(err,
                    "the magnetometer's field direction turns with the gyroscope's "
                    "prediction at correlation"))
        << err;
    EXPECT_TRUE(has(err, "(per axis x ")) << err;
    EXPECT_FALSE(has(err, "point against each other")) << err;  // not told as upside down
  }
}

// Every axis of every sensor of an IMU turning slowly (gravity seen by the accelerometer),
// with and without a magnetometer; the clean recording gives no warning.
TEST_F(InputCheckCli, EachFlippedAxisOfASlowlyTurningImuIsNamed) {
  const fs::path cfg = kSource / "configs/single_segment.yaml";
  auto run_single = [&](const Table& t, const std::string& name) {
    const fs::path p = dir() / (name + ".csv");
    write_table(t, p);
    const CliResult r = run_kinfuse("run --quiet --config " + q(cfg) + " --recording " + q(p) +
                                        " --out " + q(dir() / "out" / name),
                                    dir());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.err;
  };
  for (const bool with_mag : {true, false}) {
    const Table clean = slow_motion({"imu"}, with_mag);
    EXPECT_EQ(input_warning(run_single(clean, "slow_clean")), "") << with_mag;
    for (const char* sensor : {"acc", "gyr", "mag"}) {
      if (!with_mag && sensor[0] == 'm') continue;
      for (const char* axis : {"x", "y", "z"}) {
        const std::string column = std::string("imu_") + sensor + "_" + axis;
        Table t = clean;
        t.scale(column, -1.0);
        const std::string err = run_single(t, "slow_" + column);
        EXPECT_TRUE(has(err, "the sign of " + column + " is flipped")) << with_mag << err;
        EXPECT_TRUE(has(err, " with " + column + " negated")) << err;
        // The other two axes of the same sensor are not named.
        for (const char* other : {"x", "y", "z"})
          if (other != std::string(axis)) {
            EXPECT_FALSE(has(err, std::string("the sign of imu_") + sensor + "_" + other)) << err;
          }
      }
    }
  }
}

// One horizontal accelerometer axis of a shank flipped in a walk: the accelerometer carries the
// shank's own acceleration, so only the gravity direction at the ankle while the foot is still
// (the lever arm removed) shows it; with and without the magnetometer columns.
TEST_F(InputCheckCli, FlippedHorizontalShankAccelerometerAxisOfAWalkIsNamed) {
  for (const bool with_mag : {true, false})
    for (const std::string column : {"r_shank_acc_x", "r_shank_acc_z"}) {
      const std::string err =
          run(mistake("pivot_flip_" + column + (with_mag ? "" : "_nomag"), [&](Table& t) {
            if (!with_mag) t.drop("_mag_");
            t.scale(column, -1.0);
          }));
      EXPECT_TRUE(has(err, "segment 'r_shank'")) << err;
      EXPECT_TRUE(has(err, "IMU 'r_shank' (" + column + "_*): the sign of " + column +
                               " is flipped, the IMU's axes no longer form a right-handed frame"))
          << column << ": " << err;
      EXPECT_TRUE(has(err, "the gravity direction at the r_ankle")) << err;
      EXPECT_TRUE(has(err, " with " + column + " negated (correlation ")) << err;
      for (const char* other : {"x", "y", "z"})
        if (column.back() != other[0]) {
          EXPECT_FALSE(has(err, std::string("the sign of r_shank_acc_") + other)) << err;
        }
      EXPECT_FALSE(has(err, "the sign of l_shank")) << err;
    }
}

// One horizontal accelerometer axis of a thigh or a foot flipped in a walk without magnetometer:
// named from the joint centres (the specific force moved to the hip, knee or ankle from both
// sides' IMUs has one norm), with the segment, the column and the joints in the message.
TEST_F(InputCheckCli, FlippedHorizontalThighOrFootAccelerometerAxisOfAWalkIsNamed) {
  for (const std::string column :
       {"r_thigh_acc_x", "l_thigh_acc_z", "l_foot_acc_x", "r_foot_acc_z"}) {
    const std::string err = run(mistake("joint_flip_" + column, [&](Table& t) {
      t.drop("_mag_");
      t.scale(column, -1.0);
    }));
    const std::string segment = column.substr(0, column.size() - 6);
    EXPECT_TRUE(has(err, "segment '" + segment + "'")) << err;
    EXPECT_TRUE(has(err, "IMU '" + segment + "' (" + column + "_*): the sign of " + column +
                             " is flipped, the IMU's axes no longer form a right-handed frame"))
        << column << ": " << err;
    EXPECT_TRUE(has(err, "has one norm from both sides")) << err;
    EXPECT_TRUE(has(
        err, segment.substr(0, 2) + (segment.find("foot") != std::string::npos ? "ankle" : "hip")))
        << err;
    EXPECT_TRUE(has(err, " with " + column + " negated (")) << err;
    // No other column is named.
    std::istringstream lines(err);
    for (std::string line; std::getline(lines, line);)
      if (has(line, "the sign of ")) {
        EXPECT_TRUE(has(line, "the sign of " + column + " ")) << line;
      }
  }
}

// Clean walks with the IMUs 10 deg and 3 cm from their described mounting, with and without
// soft-tissue motion: the pivot's turns name no axis.
TEST_F(InputCheckCli, CleanWalksWithMountingErrorsNameNoFlippedAxis) {
  for (const std::string& args :
       {std::string("--condition treadmill --seed 2 --mount-error-deg 10 --lever-arm-error-cm 3"),
        std::string("--condition walkway --seed 1 --mount-error-deg 10 --lever-arm-error-cm 3 "
                    "--soft-tissue"),
        std::string("--condition stairs_loop --seed 1 --mount-error-deg 10 --lever-arm-error-cm 3 "
                    "--soft-tissue")}) {
    const fs::path out = dir() / ("mounted_" + std::to_string(args.size()));
    const CliResult s =
        run_kinfuse("simulate " + args + " --minutes 1.5 --out " + q(out) + " --quiet", dir());
    ASSERT_EQ(s.exit_code, 0) << s.err;
    for (const auto& e : fs::directory_iterator(out)) {
      if (e.path().extension() != ".csv") continue;
      const fs::path desc = out / (e.path().stem().string() + "_description.yaml");
      const std::string err = run(e.path(), "", desc);
      EXPECT_FALSE(has(err, "is flipped")) << args << ": " << err;
    }
  }
}

// Without a magnetometer: the gyroscope's unit from its range and from the accelerometer's turns,
// the time column's rate from the turn of gravity (IMUs that turn slowly).
TEST_F(InputCheckCli, UnitsWithoutMagnetometerAreNamed) {
  const std::string rad = run(mistake("nomag_rad_under_deg", [](Table& t) {
    t.drop("_mag_");
    t.rename("r_thigh_gyr_x_rad_s", "r_thigh_gyr_x_deg_s");
    t.rename("r_thigh_gyr_y_rad_s", "r_thigh_gyr_y_deg_s");
    t.rename("r_thigh_gyr_z_rad_s", "r_thigh_gyr_z_deg_s");
  }));
  EXPECT_TRUE(has(rad, "IMU 'r_thigh' (r_thigh_gyr_*): where its accelerometer's direction turns"))
      << rad;
  EXPECT_TRUE(has(rad, "rad/s read as deg/s")) << rad;
  const std::string deg = run(mistake("nomag_deg_under_rad", [](Table& t) {
    t.drop("_mag_");
    t.scale("l_shank_gyr_", 180.0 / M_PI);
  }));
  EXPECT_TRUE(has(deg, "IMU 'l_shank' (l_shank_gyr_*): where its accelerometer's direction turns"))
      << deg;
  EXPECT_TRUE(has(deg, "deg/s read as rad/s")) << deg;
  const std::string acc = run(mistake("nomag_acc_in_g", [](Table& t) {
    t.drop("_mag_");
    t.scale("hat_acc_", 1.0 / 9.81);
  }));
  EXPECT_TRUE(has(acc, "IMU 'hat': standing |acc| 1.01 (hat_acc_*)")) << acc;
  EXPECT_EQ(input_warning(run(mistake("nomag_clean", [](Table& t) { t.drop("_mag_"); }))), "");
}

// A walk without magnetometer whose time column runs 20 % slow or fast: the tangential
// acceleration at the joint centres against dw/dt from the time column names it.
TEST_F(InputCheckCli, TimeColumnOfAWalkAtAnotherRateWithoutMagnetometerIsNamed) {
  for (const double c : {1.2, 0.8}) {
    const std::string err = run(mistake("nomag_time_" + std::to_string(c), [&](Table& t) {
      t.drop("_mag_");
      for (auto& r : t.rows) r[0] *= c;
    }));
    EXPECT_TRUE(has(err, "the time column runs at another rate than the data")) << c << err;
    EXPECT_TRUE(has(err, "tangential acceleration at the joint centres")) << err;
  }
  EXPECT_EQ(input_warning(run(mistake("nomag_time_clean", [](Table& t) { t.drop("_mag_"); }))), "");
}

TEST_F(InputCheckCli, TimeColumnAtAnotherRateWithoutMagnetometerIsNamed) {
  const fs::path cfg = kSource / "configs/pendulum_repoimu.yaml";
  Table t = slow_motion({"seg1", "seg2", "seg3"}, false);
  const fs::path clean = dir() / "slow3_clean.csv";
  write_table(t, clean);
  for (auto& r : t.rows) r[0] *= 1.2;
  const fs::path stretched = dir() / "slow3_rate.csv";
  write_table(t, stretched);
  auto run_it = [&](const fs::path& p) {
    const CliResult r = run_kinfuse("run --quiet --config " + q(cfg) + " --recording " + q(p) +
                                        " --out " + q(dir() / "out" / p.stem()),
                                    dir());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.err;
  };
  EXPECT_EQ(input_warning(run_it(clean)), "");
  const std::string err = run_it(stretched);
  EXPECT_TRUE(has(err,
                  "every IMU's gyroscope turns 1.20 times as far as its accelerometer's "
                  "gravity direction shows (3 IMUs"))
      << err;
  EXPECT_TRUE(has(err, "the time column runs at another rate than the data")) << err;
}

// No false alarm: the shipped configs on the real recordings of ../shared/data and on a clean
// stairs walk.
TEST_F(InputCheckCli, RealRecordingsAndShippedConfigsGiveNoInputWarning) {
  if (!fs::exists(kShared / "data")) GTEST_SKIP() << "../shared/data not found";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"diodem_arm.yaml", "diodem_arm/trial1.csv"},
      {"pendulum_repoimu.yaml", "repoimu/pendulum_test03_trial1.csv"},
      {"pendulum_repoimu.yaml", "repoimu/pendulum_test04_trial3.csv"},
      {"pendulum_repoimu.yaml", "repoimu/pendulum_test06_trial3.csv"},
      {"single_segment.yaml", "repoimu/tstick_test02_trial1.csv"},
      {"single_segment.yaml", "repoimu/tstick_test07_trial1.csv"},
      {"single_segment.yaml", "broad/02_undisturbed_slow_rotation_B.csv"},
      {"single_segment.yaml", "broad/07_undisturbed_fast_rotation_B.csv"},
      {"single_segment.yaml", "broad/16_undisturbed_fast_translation_B.csv"},
      {"single_segment.yaml", "broad/30_disturbed_stationary_magnet_C.csv"},
  };
  for (const auto& [cfg, rec] : cases) {
    if (!fs::exists(kShared / "data" / rec)) continue;
    const CliResult r = run_kinfuse("run --quiet --config " + q(kSource / "configs" / cfg) +
                                        " --recording " + q(kShared / "data" / rec) + " --out " +
                                        q(dir() / "real" / fs::path(rec).stem()),
                                    dir());
    EXPECT_EQ(r.exit_code, 0) << rec << ": " << r.err;
    EXPECT_EQ(input_warning(r.err), "") << rec << " (" << cfg << ")";
    // The same without the magnetometer: units, time and handedness from gyroscope and
    // accelerometer alone.
    Table t = read_table(kShared / "data" / rec);
    t.drop("_mag_");
    const fs::path nomag = dir() / (fs::path(rec).stem().string() + "_nomag.csv");
    write_table(t, nomag);
    const CliResult n =
        run_kinfuse("run --quiet --config " + q(kSource / "configs" / cfg) + " --recording " +
                        q(nomag) + " --out " + q(dir() / "real" / nomag.stem()),
                    dir());
    EXPECT_EQ(n.exit_code, 0) << rec << ": " << n.err;
    EXPECT_EQ(input_warning(n.err), "") << rec << " without magnetometer (" << cfg << ")";
  }
  for (const char* cfg : {"lower_body_7.yaml", "lower_body_7_magfree.yaml",
                          "lower_body_7_paper.yaml", "right_leg.yaml"}) {
    const std::string err =
        run_kinfuse("run --quiet --config " + q(kSource / "configs" / cfg) + " --recording " +
                        q(walk()) + " --out " + q(dir() / "cfg" / cfg),
                    dir())
            .err;
    EXPECT_EQ(err.find("warning"), std::string::npos) << cfg << ": " << err;
  }
}

// The stairs loop and a walk in the gait lab's bent field (the joint-angle plausibility check
// may speak on these uncalibrated runs; the input check must not).
TEST_F(InputCheckCli, CleanStairsAndGaitLabWalksGiveNoInputWarning) {
  for (const std::string& args : {std::string("--condition stairs_loop --seed 4"),
                                  std::string("--condition treadmill --field gait_lab --seed 5")}) {
    const fs::path out = dir() / ("clean_" + std::to_string(args.size()));
    const CliResult s =
        run_kinfuse("simulate " + args + " --minutes 1.5 --out " + q(out) + " --quiet", dir());
    ASSERT_EQ(s.exit_code, 0) << s.err;
    for (const auto& e : fs::directory_iterator(out)) {
      if (e.path().extension() != ".csv") continue;
      const fs::path desc = out / (e.path().stem().string() + "_description.yaml");
      const std::string err = run(e.path(), "", desc);
      EXPECT_EQ(input_warning(err), "") << args << ": " << err;
    }
  }
}

}  // namespace
}  // namespace kinfuse::hardening
