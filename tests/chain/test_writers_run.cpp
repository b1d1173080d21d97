// run_recording() over an in-memory driver, and the estimate writers (CSV, .mot, .sto): the
// files' headers and rows, and nothing left behind when a run fails.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "analytic_motion.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core {
namespace {

namespace fs = std::filesystem;

/// Frames of the analytic 2-segment motion from t0, `rows` of them; throws at row `fail_at`.
class AnalyticDriver : public SensorDriver {
 public:
  AnalyticDriver(double t0, int rows, int fail_at = -1)
      : motion_(test::chain_motion(2)), t0_(t0), rows_(rows), fail_at_(fail_at) {
    layout_.imu_sources = {"i0", "i1"};
  }
  void open(const std::string&) override {}
  const RecordingLayout& layout() const override { return layout_; }
  bool read(Frame& f) override {
    if (row_ == rows_) return false;
    if (row_ == fail_at_) throw DataError("analytic.csv:" + std::to_string(row_ + 2) + ": bad row");
    f.t = t0_ + 0.01 * row_;
    for (std::size_t k = 0; k < 2; ++k) {
      f.imus[k].gyr = test::omega(motion_[k], f.t);
      f.imus[k].acc = test::specific_force(motion_, k, f.t);
    }
    ++row_;
    return true;
  }

 private:
  std::vector<test::SegmentMotion> motion_;
  RecordingLayout layout_;
  double t0_;
  int rows_, fail_at_, row_ = 0;
};

/// The 2-segment oracle chain; the oracle's start-up time is the first frame minus one step.
std::unique_ptr<Chain> oracle_chain(PluginLoader& loader, double t_start, double still_s) {
  std::ostringstream os;
  os.precision(17);
  os << "kinfuse_topology: 1\nname: two\nstartup: {still_seconds: " << still_s << "}\n"
     << "switching: {policy: test_root}\nsegments:\n"
     << "  - {name: s0, imu: i0, root: true, model: test_rigid, model_params: {points: "
        "{J0: [0.03, 0.2, -0.02], J1: [0.01, 0.22, -0.03]}, contact: J0}, filter: test_oracle, "
        "filter_params: {t0: "
     << t_start - 0.01 << "}}\n"
     << "  - {name: s1, imu: i1, model: test_rigid, model_params: {points: {J1: [0.02, 0.18, "
        "0.01]}}, filter: test_oracle, filter_params: {segment: 1, t0: "
     << t_start - 0.01 << "}}\n"
     << "joints:\n  - {name: J1, proximal: s1, distal: s0, angles: knee_right}\n";
  const Topology t = parse_topology(parse_config_text(os.str(), "two.yaml"));
  check_topology(t);
  RecordingLayout layout;
  layout.imu_sources = {"i0", "i1"};
  return std::make_unique<Chain>(t, layout, loader);
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

class RunAndWrite : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("kinfuse_chain_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::size_t files_in_dir() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), {}));
  }
  fs::path dir_;
  PluginLoader loader_{{KINFUSE_CHAIN_TEST_PLUGIN_DIR}};
};

TEST_F(RunAndWrite, RunStepsEveryFrameIncludingTheStillPeriodAndWritesThreeFiles) {
  const double t0 = 0.37;
  auto chain = oracle_chain(loader_, t0, 0.25);
  AnalyticDriver driver(t0, 120);
  EstimateOutputs outputs((dir_ / "run").string());
  std::vector<double> times;
  FunctionSink collect([&](const ChainOutput& o) { times.push_back(o.t); });
  MultiSink both;
  both.add(outputs);
  both.add(collect);
  const RunSummary s = run_recording(*chain, driver, both);
  EXPECT_EQ(s.samples, 120u);
  EXPECT_EQ(s.still_frames, 25u);
  EXPECT_NEAR(s.duration_s, 1.19, 1e-9);
  EXPECT_EQ(s.root_switches, 0u);
  EXPECT_GT(s.realtime_factor, 0.0);
  ASSERT_EQ(times.size(), 120u);
  EXPECT_NEAR(times.front(), t0, 1e-12);
  // The oracle's clock advanced by exactly the first dt (mean still spacing): its state at the
  // last frame is the true one.
  const auto m = test::chain_motion(2);
  EXPECT_LT(angle_between(chain->output().segments[1].q, test::orientation(m[1], t0 + 1.19)), 1e-9);

  const auto csv = read_lines(dir_ / "run_estimates.csv");
  ASSERT_EQ(csv.size(), 121u);
  EXPECT_EQ(csv[0],
            "t_s,s0_est_qw,s0_est_qx,s0_est_qy,s0_est_qz,s1_est_qw,s1_est_qx,s1_est_qy,s1_est_qz,"
            "J1_est_angle_flex_deg,J1_est_angle_add_deg,J1_est_angle_rot_deg,root,no_load,"
            "s0_est_innovation,s0_est_cov_trace,s1_est_innovation,s1_est_cov_trace");
  EXPECT_EQ(std::count(csv[5].begin(), csv[5].end(), ','), 17);
  EXPECT_NE(csv[5].find(",s0,0,"), std::string::npos) << csv[5];

  const auto mot = read_lines(dir_ / "run.mot");
  ASSERT_GE(mot.size(), 8u);
  EXPECT_EQ(mot[1], "version=1");
  EXPECT_EQ(mot[2], "nRows=120");
  EXPECT_EQ(mot[3], "nColumns=4");
  EXPECT_EQ(mot[4], "inDegrees=yes");
  EXPECT_EQ(mot[5], "endheader");
  EXPECT_EQ(mot[6], "time\tJ1_flex\tJ1_add\tJ1_rot");
  EXPECT_EQ(mot.size(), 127u);
  // The knee angle in the .mot is the clinical angle of the true orientations, in degrees.
  {
    std::istringstream row(mot.back());
    double t = 0, flex = 0;
    row >> t >> flex;
    const Quat qp = test::orientation(m[1], t), qd = test::orientation(m[0], t);
    const Vec3 a = clinical_joint_angles(qp, qd, clinical_signs(AnglePreset::kKneeRight));
    EXPECT_NEAR(flex, a.x() * 180.0 / std::numbers::pi, 1e-4);
  }

  const auto sto = read_lines(dir_ / "run.sto");
  ASSERT_GE(sto.size(), 9u);
  EXPECT_EQ(sto[0], "DataRate=100.000000");
  EXPECT_EQ(sto[1], "DataType=Quaternion");
  EXPECT_EQ(sto[2], "version=3");
  EXPECT_EQ(sto[6], "endheader");
  EXPECT_EQ(sto[7], "time\ts0\ts1");
  EXPECT_EQ(sto.size(), 128u);
  {
    // Each cell is w,x,y,z of a unit quaternion with w >= 0.
    std::istringstream row(sto.back());
    std::string t, cell;
    row >> t >> cell;
    double w, x, y, z;
    char c1, c2, c3;
    std::istringstream q(cell);
    q >> w >> c1 >> x >> c2 >> y >> c3 >> z;
    EXPECT_EQ(c1, ',');
    EXPECT_NEAR(w * w + x * x + y * y + z * z, 1.0, 1e-6);
    EXPECT_GE(w, 0.0);
  }
  EXPECT_EQ(files_in_dir(), 3u);  // no temporary left
}

TEST_F(RunAndWrite, FailedRunLeavesNoOutputFiles) {
  auto chain = oracle_chain(loader_, 0.37, 0.25);
  AnalyticDriver driver(0.37, 120, 80);
  {
    EstimateOutputs outputs((dir_ / "run").string());
    EXPECT_THROW(run_recording(*chain, driver, outputs), DataError);
  }
  EXPECT_EQ(files_in_dir(), 0u);
}

TEST_F(RunAndWrite, WriterNotFinishedLeavesNothingAndFinishedOneIsComplete) {
  {
    AtomicFile f(dir_ / "a.txt");
    std::fputs("partial", f.stream());
    EXPECT_TRUE(fs::exists(f.temporary()));
    EXPECT_FALSE(fs::exists(dir_ / "a.txt"));
  }
  EXPECT_EQ(files_in_dir(), 0u);
  {
    AtomicFile f(dir_ / "b.txt");
    std::fputs("all", f.stream());
    f.commit();
  }
  EXPECT_EQ(read_lines(dir_ / "b.txt"), std::vector<std::string>{"all"});
  EXPECT_EQ(files_in_dir(), 1u);
}

TEST_F(RunAndWrite, UnwritableTargetIsADataErrorNamingThePath) {
  try {
    AtomicFile f(dir_ / "no_such_dir" / "x.csv");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir"), std::string::npos) << e.what();
  }
}

TEST_F(RunAndWrite, RecordingShorterThanTheStillPeriodStartsFromAllItsFrames) {
  auto chain = oracle_chain(loader_, 0.37, 5.0);
  AnalyticDriver driver(0.37, 30);
  FunctionSink none([](const ChainOutput&) {});
  const RunSummary s = run_recording(*chain, driver, none);
  EXPECT_EQ(s.still_frames, 30u);
  EXPECT_EQ(s.samples, 30u);
  AnalyticDriver empty(0.37, 0);
  auto chain2 = oracle_chain(loader_, 0.37, 0.25);
  EXPECT_THROW(run_recording(*chain2, empty, none), DataError);
}

}  // namespace
}  // namespace kinfuse::core
