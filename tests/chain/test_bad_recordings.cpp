// Bad recordings through the `kinfuse run` binary with configs/single_segment.yaml: each gives
// a clear error (exit 1, message naming the file) and no output files, or a documented skip
// with complete outputs.
//   NaN rows      -> skip: the filter gets NaN and predicts only; every row is still written.
//   gap in time   -> skip: the filter predicts across the gap; every row is still written.
//   time backwards, missing column, truncated last line -> error, nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

class BadRecordings : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("kinfuse_bad_rec_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A still IMU, 100 Hz, `rows` rows; `edit(row, fields)` may change a row's fields.
  fs::path write_recording(int rows,
                           const std::function<void(int, std::vector<std::string>&)>& edit,
                           bool drop_acc_z = false, bool truncate_last = false) {
    const fs::path p = dir_ / "rec.csv";
    std::ofstream f(p);
    f << "t_s,imu_gyr_x_rad_s,imu_gyr_y_rad_s,imu_gyr_z_rad_s,imu_acc_x_m_s2,imu_acc_y_m_s2"
      << (drop_acc_z ? "" : ",imu_acc_z_m_s2") << ",imu_mag_x_uT,imu_mag_y_uT,imu_mag_z_uT\n";
    for (int i = 0; i < rows; ++i) {
      std::ostringstream t;
      t.precision(10);
      t << 0.01 * i;
      std::vector<std::string> v = {t.str(), "0.001", "-0.002", "0.0005", "0.1", "9.8"};
      if (!drop_acc_z) v.push_back("0.2");
      for (const char* m : {"20.0", "-40.0", "3.0"}) v.push_back(m);
      if (edit) edit(i, v);
      std::string line;
      for (std::size_t k = 0; k < v.size(); ++k) line += (k ? "," : "") + v[k];
      if (truncate_last && i == rows - 1) {
        f << line.substr(0, line.size() / 2);  // cut mid-row, no newline
      } else {
        f << line << "\n";
      }
    }
    return p;
  }

  Result run(const fs::path& recording) {
    const std::string cmd = std::string("\"") + KINFUSE_BINARY + "\" run --config \"" +
                            KINFUSE_SOURCE_DIR + "/configs/single_segment.yaml\" --recording \"" +
                            recording.string() + "\" --out \"" + (dir_ / "out" / "est").string() +
                            "\" --set body.imu=imu > \"" + (dir_ / "stdout").string() + "\" 2> \"" +
                            (dir_ / "stderr").string() + "\"";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(dir_ / "stdout");
    r.err = slurp(dir_ / "stderr");
    return r;
  }

  std::size_t outputs() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_ / "out"), {}));
  }
  void expect_complete_outputs(std::size_t rows) {
    EXPECT_EQ(outputs(), 3u);
    EXPECT_EQ(line_count(dir_ / "out" / "est_estimates.csv"), rows + 1);
    EXPECT_EQ(line_count(dir_ / "out" / "est.mot"), rows + 7);
    EXPECT_EQ(line_count(dir_ / "out" / "est.sto"), rows + 8);
  }
  void expect_clear_error(const Result& r, const std::string& what) {
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("rec.csv"), std::string::npos)
        << "error does not name the file: " << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos)
        << "error does not say '" << what << "': " << r.err;
    EXPECT_EQ(outputs(), 0u) << "partial output left behind";
  }

  fs::path dir_;
};

TEST_F(BadRecordings, GoodRecordingWritesAllRowsAndASummary) {
  const Result r = run(write_recording(300, nullptr));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_complete_outputs(300);
  EXPECT_NE(r.out.find("300 samples"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("real-time factor"), std::string::npos) << r.out;
}

TEST_F(BadRecordings, NanRowsAreSkippedByTheFilterAndEveryRowIsWritten) {
  const Result r = run(write_recording(300, [](int i, std::vector<std::string>& v) {
    if (i >= 150 && i < 160) {
      for (std::size_t k = 1; k < v.size(); ++k) v[k] = "nan";
    }
    if (i == 170) v[4] = "";  // an empty field is missing too
  }));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_complete_outputs(300);
  // The estimate stays finite through the NaN rows.
  const std::string csv = slurp(dir_ / "out" / "est_estimates.csv");
  std::istringstream rows(csv);
  std::string line;
  std::getline(rows, line);
  while (std::getline(rows, line)) {
    std::istringstream cells(line);
    std::string t, qw;
    std::getline(cells, t, ',');
    std::getline(cells, qw, ',');
    ASSERT_TRUE(std::isfinite(std::stod(qw))) << line;
  }
}

TEST_F(BadRecordings, GapInTimeIsBridgedAndEveryRowIsWritten) {
  const Result r = run(write_recording(300, [](int i, std::vector<std::string>& v) {
    if (i >= 200) v[0] = std::to_string(0.01 * i + 2.0);
  }));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_complete_outputs(300);
}

TEST_F(BadRecordings, TimeGoingBackwardsIsAnErrorAndLeavesNoOutput) {
  const Result r = run(write_recording(300, [](int i, std::vector<std::string>& v) {
    if (i == 220) v[0] = "1.5";
  }));
  expect_clear_error(r, ":222");  // the offending line of the file
}

TEST_F(BadRecordings, MissingColumnIsAnErrorAndLeavesNoOutput) {
  const Result r = run(write_recording(300, nullptr, /*drop_acc_z=*/true));
  expect_clear_error(r, "imu");
}

TEST_F(BadRecordings, TruncatedLastLineIsAnErrorAndLeavesNoOutput) {
  const Result r = run(write_recording(300, nullptr, false, /*truncate_last=*/true));
  expect_clear_error(r, ":301");
}

}  // namespace
