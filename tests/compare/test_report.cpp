// The HTML report: self-contained, one inline SVG per figure, every figure present when the
// page is rendered by headless Chromium.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse_core/eval/compare.hpp"
#include "kinfuse_core/eval/paper.hpp"
#include "kinfuse_core/eval/report.hpp"

namespace kinfuse::core::eval {
namespace {

namespace fs = std::filesystem;

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// A hand-made result of a 6-minute trial: two joints with a known error, strides at minutes 1
// and 5, one segment with an orientation trace.
TrialResult synthetic_result(const std::string& variant, double offset_deg) {
  TrialResult r;
  r.recording = "treadmill_4kmh_s1";
  r.variant = variant;
  r.joints = {"r_knee", "l_knee"};
  r.segments_scored = {"r_shank"};
  std::vector<double> t, est, ref, err;
  for (int i = 0; i < 6 * 60 * 100; ++i) {
    t.push_back(i / 100.0);
    ref.push_back(30.0 + 25.0 * std::sin(2.0 * M_PI * t.back() / 1.1));
    est.push_back(ref.back() + offset_deg * std::sin(0.3 * i));
  }
  err = angle_errors_deg(est, ref);
  const auto windows = paper_windows(t.front(), t.back());
  for (const auto& j : r.joints)
    for (const auto& s : score_windows(t, err, est, ref, windows))
      r.metrics.push_back({r.recording, variant, j, "flex", s.window, s});
  for (const auto& s : score_windows(t, err, {}, {}, windows))
    r.metrics.push_back({r.recording, variant, "r_shank", "orientation", s.window, s});
  for (const char* slot : {"min1", "min5"}) {
    StrideExcerpt ex;
    ex.slot = slot;
    for (int i = 0; i < 110; ++i) {
      ex.t.push_back(100.0 + i / 100.0);
      ex.right_root.push_back(i < 55 ? 1 : 0);
    }
    for (std::size_t j = 0; j < r.joints.size(); ++j) {
      ex.est_deg.emplace_back(est.begin(), est.begin() + 110);
      ex.ref_deg.emplace_back(ref.begin(), ref.begin() + 110);
    }
    r.strides.push_back(ex);
  }
  OrientationTrace tr;
  tr.segment = "r_shank";
  for (std::size_t i = 0; i < t.size(); i += 50) {
    tr.t.push_back(t[i]);
    tr.err_deg.push_back(std::abs(err[i]));
  }
  r.orientation.push_back(tr);
  r.summary.samples = t.size();
  r.summary.duration_s = t.back();
  r.step_us_per_sample = 12.5;
  return r;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("kinfuse-report-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// 2 variants x 4 kinds of figure (stride, joint box, orientation box, orientation trace).
constexpr std::size_t kExpectedFigures = 8;

TEST_F(ReportTest, SelfContainedPageWithOneInlineSvgPerFigureAndThePapersNumbers) {
  const std::vector<TrialResult> results{synthetic_result("model_ekf", 2.0),
                                         synthetic_result("mekf", 1.0)};
  const auto path = dir_ / "report.html";
  const ReportSummary s = write_html_report(path, results);
  EXPECT_EQ(s.figures, kExpectedFigures);
  const std::string html = slurp(path);
  EXPECT_EQ(count_of(html, "<figure class=\"kf-figure\""), kExpectedFigures);
  EXPECT_EQ(count_of(html, "<svg"), kExpectedFigures);
  EXPECT_EQ(count_of(html, "data-kind=\"stride\""), 2u);
  EXPECT_NE(html.find("<meta name=\"kinfuse-figure-count\" content=\"8\">"), std::string::npos);
  // Offline: no scripts, stylesheets, images or links to fetch.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href='http"), std::string::npos);
  // The paper's 4 km/h numbers appear beside ours (r knee median 3.9, Pearson 0.94).
  EXPECT_NE(html.find("3.9"), std::string::npos);
  EXPECT_NE(html.find("0.94"), std::string::npos);
  EXPECT_NE(html.find("treadmill 4 km/h"), std::string::npos);
  // Figure element ids are unique across the page (each SVG's ids are prefixed).
  EXPECT_EQ(count_of(html, "id=\"f1_gnuplot_canvas\""), 1u);
  EXPECT_EQ(count_of(html, "id=\"f8_gnuplot_canvas\""), 1u);
}

std::string find_chromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return name;
  }
  return {};
}

std::string run_capture(const std::string& cmd) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(cmd.c_str(), "r"), ::pclose);
  if (!pipe) return {};
  std::string out;
  std::array<char, 4096> buf;
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe.get())) > 0) out.append(buf.data(), n);
  return out;
}

TEST_F(ReportTest, HeadlessChromiumRendersEveryFigure) {
  const std::string chromium = find_chromium();
  if (chromium.empty())
    GTEST_SKIP() << "chromium is not installed (Debian: apt-get install chromium; "
                    "tools/install-deps.sh installs it): the rendering check is skipped";
  const std::vector<TrialResult> results{synthetic_result("model_ekf", 2.0),
                                         synthetic_result("mekf", 1.0)};
  const auto path = dir_ / "report.html";
  write_html_report(path, results);
  const auto profile = dir_ / "profile";
  fs::create_directories(profile);
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --user-data-dir=" +
      profile.string();
  const std::string dom =
      run_capture(chromium + flags + " --dump-dom file://" + path.string() + " 2>/dev/null");
  ASSERT_FALSE(dom.empty()) << "chromium printed no DOM";
  EXPECT_EQ(count_of(dom, "class=\"kf-figure\""), kExpectedFigures);
  // Each figure's SVG survived parsing as an svg element with its plot inside.
  EXPECT_EQ(count_of(dom, "<svg"), kExpectedFigures);
  EXPECT_GE(count_of(dom, "<path"), kExpectedFigures);
  EXPECT_NE(dom.find("</html>"), std::string::npos);
}

TEST(PaperNumbers, ConditionsMatchedByRecordingNameAndJointSides) {
  EXPECT_EQ(detect_condition("treadmill_4kmh_homogeneous_s2"), PaperCondition::kTreadmill4);
  EXPECT_EQ(detect_condition("treadmill_6kmh_gait_lab_s1"), PaperCondition::kTreadmill6);
  EXPECT_EQ(detect_condition("stairs_loop_s3"), PaperCondition::kStairs);
  EXPECT_EQ(detect_condition("tstick_test02_trial1"), PaperCondition::kNone);
  EXPECT_DOUBLE_EQ(paper_median_deg(PaperCondition::kTreadmill4, "l_knee"), 3.7);
  EXPECT_DOUBLE_EQ(paper_median_deg(PaperCondition::kTreadmill4, "r_hip"), 3.0);
  EXPECT_TRUE(std::isnan(paper_median_deg(PaperCondition::kTreadmill4, "r_ankle")));
  EXPECT_DOUBLE_EQ(paper_median_deg(PaperCondition::kStairs, "r_ankle"), 2.7);
  EXPECT_DOUBLE_EQ(paper_pearson_r(PaperCondition::kTreadmill6, "l_ankle"), 0.71);
  EXPECT_DOUBLE_EQ(paper_pearson_r(PaperCondition::kStairs, "r_hip"), 0.99);
  EXPECT_EQ(recording_group("treadmill_4kmh_gait_lab_s12"), "treadmill_4kmh_gait_lab");
  EXPECT_EQ(recording_group("stairs_loop"), "stairs_loop");
}

TEST(VariantSyntax, NameConfigAndOverridesWithListValuesKeptWhole) {
  const VariantSpec v = parse_variant(
      "mekf=configs/lower_body_7.yaml,segments.*.filter=mekf,"
      "r_foot.model_params.q_si=[1, 0, 0, 0]");
  EXPECT_EQ(v.name, "mekf");
  EXPECT_EQ(v.topology, fs::path("configs/lower_body_7.yaml"));
  ASSERT_EQ(v.overrides.size(), 2u);
  EXPECT_EQ(v.overrides[0], "*.filter=mekf");
  EXPECT_EQ(v.overrides[1], "r_foot.model_params.q_si=[1, 0, 0, 0]");
  EXPECT_THROW(parse_variant("configs/lower_body_7.yaml"), DataError);
  EXPECT_THROW(parse_variant("x=cfg.yaml,notakeyvalue"), DataError);
  const RecordingSpec r = parse_recording("data/tstick_test02_trial1.csv,*.imu=stick");
  EXPECT_EQ(r.name, "tstick_test02_trial1");
  ASSERT_EQ(r.overrides.size(), 1u);
  EXPECT_EQ(r.overrides[0], "*.imu=stick");
}

}  // namespace
}  // namespace kinfuse::core::eval
