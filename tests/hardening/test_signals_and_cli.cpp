// The command line under hostile conditions: SIGINT/SIGTERM/SIGHUP remove
// every temporary and exit 128+N (compare's report folder and its gnuplot too); a full stdout is an
// error; `simulate --trial` stays inside
// --out; a description's body mass and height are checked.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "cli_util.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core {
namespace {

namespace fs = std::filesystem;
using hardening::q;
using hardening::run_kinfuse;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("kinfuse_cli_") + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::size_t temporaries(const fs::path& d) const {
    std::size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(d)) {
      n += e.path().filename().string().find(".tmp-") != std::string::npos ? 1 : 0;
    }
    return n;
  }
  fs::path dir_;
};

TEST_F(Cli, FatalSignalsRemoveEveryTemporaryAndExit128PlusN) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    SCOPED_TRACE(sig);
    const fs::path out = dir_ / (std::string("sim") + std::to_string(sig));
    fs::create_directories(out);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::signal(sig, SIG_DFL);  // not inherited as ignored from the test runner
      const std::string o = out.string();
      ::execl(KINFUSE_BINARY, KINFUSE_BINARY, "simulate", "--condition", "treadmill", "--minutes",
              "30", "--seed", "1", "--quiet", "--out", o.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Wait until the recording's temporary file exists (the run is then writing), then signal.
    bool writing = false;
    for (int i = 0; i < 6000 && !writing; ++i) {
      writing = temporaries(out) > 0;
      if (!writing) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(writing) << "kinfuse simulate never started writing";
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of handling it";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_EQ(temporaries(out), 0u);
    EXPECT_TRUE(fs::is_empty(out));
  }
}

/// The state letter of process `pid` in /proc (R, S, Z, ...), or 0 when it is gone.
char process_state(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return 0;
  const std::size_t close = stat.rfind(')');
  return close == std::string::npos || close + 2 >= stat.size() ? 0 : stat[close + 2];
}

// compare interrupted while gnuplot draws its report: its kinfuse-report-* folder is removed and
// the gnuplot process group is ended with it (none left running under PID 1).
TEST_F(Cli, InterruptedCompareLeavesNoReportFolderAndNoGnuplot) {
  const fs::path sim = dir_ / "sim";
  ASSERT_EQ(
      run_kinfuse("simulate --minutes 0.2 --seed 8 --trial walk --quiet --out " + q(sim), dir_)
          .exit_code,
      0);
  // A gnuplot that says where it runs and then draws forever.
  const fs::path fake = dir_ / "fake_gnuplot.sh";
  const fs::path pid_file = dir_ / "gnuplot.pid";
  {
    std::ofstream(fake) << "#!/bin/sh\necho $$ > " << pid_file.string() << ".tmp\nmv "
                        << pid_file.string() << ".tmp " << pid_file.string()
                        << "\nexec sleep 600\n";
  }
  fs::permissions(fake, fs::perms::owner_all);
  for (int sig : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(sig);
    fs::remove(pid_file);
    const fs::path tmp = dir_ / ("tmp" + std::to_string(sig));
    fs::create_directories(tmp);
    const std::string config =
        (fs::path(KINFUSE_SOURCE_DIR) / "configs/lower_body_7.yaml").string();
    const std::string rec = (sim / "walk.csv").string();
    const std::string out = (dir_ / ("cmp" + std::to_string(sig))).string();
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::signal(sig, SIG_DFL);
      ::setenv("TMPDIR", tmp.c_str(), 1);
      ::setenv("KINFUSE_GNUPLOT", fake.c_str(), 1);
      const std::string variant = "ekf=" + config;
      ::execl(KINFUSE_BINARY, KINFUSE_BINARY, "compare", "--variant", variant.c_str(),
              "--recording", rec.c_str(), "--out", out.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    pid_t gnuplot = 0;
    for (int i = 0; i < 12000 && gnuplot == 0; ++i) {
      std::ifstream in(pid_file);
      if (!(in >> gnuplot)) gnuplot = 0;
      if (gnuplot == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_GT(gnuplot, 0) << "compare never started gnuplot";
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of handling it";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    // The gnuplot child is gone (or a zombie its new parent has not reaped yet).
    char state = process_state(gnuplot);
    for (int i = 0; i < 500 && state != 0 && state != 'Z'; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      state = process_state(gnuplot);
    }
    EXPECT_TRUE(state == 0 || state == 'Z')
        << "gnuplot " << gnuplot << " still runs (" << state << ")";
    if (state != 0 && state != 'Z') ::kill(gnuplot, SIGKILL);
    EXPECT_TRUE(fs::is_empty(tmp)) << "temporary files left in " << tmp;
  }
}

TEST_F(Cli, SummaryToAFullStdoutIsAnError) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto r =
      run_kinfuse("simulate --condition treadmill --minutes 0.05 --seed 1 --out " + q(dir_ / "out"),
                  dir_, "/dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write to standard output"), std::string::npos) << r.err;
  const auto help = run_kinfuse("run --help", dir_, "/dev/full");
  EXPECT_NE(help.exit_code, 0);
}

TEST_F(Cli, SimulateTrialNameCannotLeaveTheOutputFolder) {
  for (const char* trial : {"../../x", "a/b", "..", "/tmp/abs"}) {
    SCOPED_TRACE(trial);
    const auto r = run_kinfuse("simulate --condition treadmill --minutes 0.05 --seed 1 --out " +
                                   q(dir_ / "out" / "inner") + " --trial '" + trial + "'",
                               dir_);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--trial"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "inner"));
}

TEST(BodyParameters, ImpossibleMassOrHeightInADescriptionIsRefusedNamingTheParameter) {
  for (const char* text :
       {"body: {mass_kg: -70}", "body: {mass_kg: 0}", "body: {mass_kg: 1e300}",
        "body: {height_m: -1.7}", "body: {height_m: 0}", "body: {height_m: 1e300}"}) {
    SCOPED_TRACE(text);
    Topology t;
    try {
      apply_description(t, parse_config_text(text, "trial_description.yaml"));
      ADD_FAILURE() << "accepted";
    } catch (const DataError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string(text).find("mass") != std::string::npos ? "body.mass_kg"
                                                                              : "body.height_m"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find("trial_description.yaml:1:"), std::string::npos) << what;
    }
  }
  Topology ok;
  apply_description(ok, parse_config_text("body: {mass_kg: 74, height_m: 1.78}", "d.yaml"));
  EXPECT_DOUBLE_EQ(ok.body_mass_kg, 74.0);
}

TEST_F(Cli, RunRefusesAnOutputPrefixThatWouldOverwriteTheRecording) {
  const fs::path rec = hardening::write_imu_recording(dir_ / "X_estimates.csv", 200, 0.0, nullptr);
  const std::string before = hardening::slurp(rec);
  const auto r = run_kinfuse(
      "run --config " + q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml") +
          " --recording " + q(rec) + " --out " + q(dir_ / "X") + " --set body.imu=imu",
      dir_);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("would overwrite the recording"), std::string::npos) << r.err;
  EXPECT_EQ(hardening::slurp(rec), before);
  EXPECT_FALSE(fs::exists(dir_ / "X.mot"));
}

TEST_F(Cli, ConfigurationThatIsADirectoryIsReportedAsSuch) {
  fs::create_directories(dir_ / "conf.yaml");
  try {
    load_config_file(dir_ / "conf.yaml");
    FAIL() << "accepted a directory";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST_F(Cli, AllZeroAccelerometerIsReportedAsZeroNotAsMissing) {
  const fs::path rec = hardening::write_imu_recording(dir_ / "rec.csv", 300, 0.0,
                                                      [](int, std::vector<std::string>& v) {
                                                        v[4] = "0";
                                                        v[5] = "0";
                                                        v[6] = "0";
                                                      });
  const auto r = run_kinfuse(
      "run --config " + q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml") +
          " --recording " + q(rec) + " --out " + q(dir_ / "est") + " --set body.imu=imu",
      dir_);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("accelerometer of zero"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("no finite accelerometer"), std::string::npos) << r.err;
}

TEST_F(Cli, CompareRefusesDuplicateVariantsNegativeJobsAndNanSkip) {
  const std::string cfg = q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml");
  const fs::path rec = hardening::write_imu_recording(dir_ / "rec.csv", 200, 0.0, nullptr);
  const std::string base = "compare --recording " + q(rec) + ",*.imu=imu --out " + q(dir_ / "cmp");
  struct Case {
    std::string args, says;
  } cases[] = {
      {" --variant a=" + cfg + " --variant a=" + cfg, "two variants are named 'a'"},
      {" --variant a=" + cfg + " --jobs -1", "--jobs"},
      {" --variant a=" + cfg + " --alignment-skip nan", "--alignment-skip"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_kinfuse(base + c.args, dir_);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "cmp"));
}

TEST_F(Cli, EveryCommandRefusesAnOptionAsAValueAndStrayPositionalArguments) {
  const std::string cfg = q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml");
  const fs::path rec = hardening::write_imu_recording(dir_ / "rec.csv", 200, 0.0, nullptr);
  const std::string run = "run --config " + cfg + " --recording " + q(rec) + " --set body.imu=imu";
  struct Case {
    std::string args, says;
  } cases[] = {
      {run + " --out --out " + q(dir_ / "B"), "option '--out' got '--out' as its value"},
      {run + " --out " + q(dir_ / "B") + " stray", "unexpected argument 'stray'"},
      {"run --config --recording " + q(rec) + " --out " + q(dir_ / "B"),
       "option '--config' got '--recording'"},
      {"simulate --out --quiet", "option '--out' got '--quiet'"},
      {"simulate --out " + q(dir_ / "sim") + " extra", "unexpected argument 'extra'"},
      {"calibrate --config " + cfg + " --recording " + q(rec) + " --out " + q(dir_ / "cal") +
           " stray",
       "unexpected argument 'stray'"},
      {"compare --recording " + q(rec) + " --out --variant a=" + cfg,
       "option '--out' got '--variant'"},
      {"compare --recording " + q(rec) + " --out " + q(dir_ / "cmp") + " --variant a=" + cfg +
           " stray",
       "unexpected argument 'stray'"},
      {"conformance csv second", "unexpected argument 'second'"},
      {"plugins --plugin-path --quiet", "option '--plugin-path' got '--quiet'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_kinfuse(c.args, dir_);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  for (const auto& e : fs::directory_iterator(dir_)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "out" || name == "rec.csv" || name == "stdout.txt" || name == "stderr.txt")
        << "written: " << name;
  }
  EXPECT_FALSE(fs::exists("--out.mot"));
}

TEST_F(Cli, CrOnlyLineEndingsAreReportedAsSuch) {
  const fs::path lf = hardening::write_imu_recording(dir_ / "lf.csv", 50, 0.0, nullptr);
  std::string text = hardening::slurp(lf);
  std::replace(text.begin(), text.end(), '\n', '\r');
  const fs::path rec = dir_ / "rec.csv";
  std::ofstream(rec, std::ios::binary) << text;
  const auto r = run_kinfuse(
      "run --config " + q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml") +
          " --recording " + q(rec) + " --out " + q(dir_ / "est") + " --set body.imu=imu",
      dir_);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("rec.csv:1: the file uses CR-only (classic Mac) line endings"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "est.mot"));
}

TEST_F(Cli, NulBytesOfAnInputAreNeverEchoedRaw) {
  const std::string cfg = q(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml");
  // In a value cell (line 3) and in a column name of the header.
  const fs::path cell = hardening::write_imu_recording(dir_ / "cell.csv", 50, 0.0,
                                                       [](int row, std::vector<std::string>& v) {
                                                         if (row == 1)
                                                           v[1] = std::string("1\0x", 3);
                                                       });
  std::string text = hardening::slurp(cell);
  text.replace(text.find("imu_mag_z_uT"), 12, std::string("imu_mag_z\0uT", 12));
  const fs::path header = dir_ / "header.csv";
  std::ofstream(header, std::ios::binary) << text;
  {
    const auto r = run_kinfuse("run --config " + cfg + " --recording " + q(cell) + " --out " +
                                   q(dir_ / "est") + " --set body.imu=imu",
                               dir_);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("cell.csv:3: column 'imu_gyr_x_rad_s'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("'1\\0x'"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\0'), std::string::npos) << r.err;
  }
  {
    const auto r = run_kinfuse("run --config " + cfg + " --recording " + q(header) + " --out " +
                                   q(dir_ / "est") + " --set body.imu=imu",
                               dir_);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("header.csv:1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("imu_mag_z\\0uT"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\0'), std::string::npos) << r.err;
  }
  // A configuration: refused at the byte, by line and column.
  try {
    parse_config_text(std::string("kinfuse_topology: 1\nname: a\0b\n", 30), "t.yaml");
    FAIL() << "accepted a NUL byte";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("t.yaml:2:8: a NUL byte"), std::string::npos) << what;
    EXPECT_EQ(what.find('\0'), std::string::npos) << what;
  }
}

TEST_F(Cli, MissingPluginPathsDirectoryOfATopologyIsReported) {
  std::string topo =
      hardening::slurp(fs::path(KINFUSE_SOURCE_DIR) / "configs" / "single_segment.yaml");
  const std::string empty = "plugin_paths: []";
  ASSERT_NE(topo.find(empty), std::string::npos);
  topo.replace(topo.find(empty), empty.size(), "plugin_paths:\n  - no_such_plugins");
  const fs::path cfg = dir_ / "topo.yaml";
  std::ofstream(cfg) << topo;
  std::size_t line = 1;
  for (std::size_t i = 0; i < topo.find("  - no_such_plugins"); ++i) line += topo[i] == '\n';
  const Topology t = read_topology(cfg);
  ASSERT_EQ(t.notes.size(), 1u);
  EXPECT_NE(t.notes[0].find("topo.yaml:" + std::to_string(line) + ":"), std::string::npos)
      << t.notes[0];
  EXPECT_NE(t.notes[0].find("no_such_plugins' does not exist"), std::string::npos) << t.notes[0];

  const fs::path rec = hardening::write_imu_recording(dir_ / "rec.csv", 300, 0.5, nullptr);
  const auto r = run_kinfuse("run --quiet --config " + q(cfg) + " --recording " + q(rec) +
                                 " --out " + q(dir_ / "est") + " --set body.imu=imu",
                             dir_);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("note: " + t.notes[0]), std::string::npos) << r.err;
}

}  // namespace
}  // namespace kinfuse::core
