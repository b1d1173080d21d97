// The estimation modes through the kinfuse executable: `kinfuse run --offline` and `--lag S` on
// a short simulated walk write the causal run's outputs (same files, columns and sample times,
// in time order), a topology's `mode:` / `lag_s:` and `--set mode=` choose the same, bad values
// name the flag, the file:line or the override, and a compare variant with `mode=offline` is
// scored as a variant of its own.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kExe = KINFUSE_EXE;
const fs::path kSource = KINFUSE_SOURCE_DIR;
const std::string kConfig = (kSource / "configs" / "lower_body_7.yaml").string();

struct Result {
  int rc = -1;
  std::string output;  ///< stdout and stderr
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, sep);) out.push_back(cell);
  return out;
}

class OfflineCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("kinfuse-offline-cli-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    // 15 s of treadmill walking (1 s still start-up), 100 Hz, 7 segments.
    const Result r = run(kExe + " simulate --minutes 0.25 --seed 3 --trial walk --quiet --out " +
                         dir_->string());
    ASSERT_EQ(r.rc, 0) << r.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    dir_ = nullptr;
  }

  static Result run(const std::string& cmd) {
    const fs::path log =
        fs::temp_directory_path() / ("kinfuse-offline-cli-" + std::to_string(::getpid()) + ".log");
    Result r;
    const int rc = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
    r.rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    r.output = slurp(log);
    fs::remove(log);
    return r;
  }
  static std::string walk() { return (*dir_ / "walk.csv").string(); }
  static std::string run_walk(const std::string& prefix, const std::string& flags,
                              const std::string& config = kConfig) {
    return kExe + " run --config " + config + " --recording " + walk() + " --out " +
           (*dir_ / prefix).string() + " " + flags;
  }
  /// A topology in the test folder: the shipped chain (included) plus `extra` lines.
  static fs::path topology(const std::string& name, const std::string& extra) {
    const fs::path p = *dir_ / name;
    std::ofstream(p) << "kinfuse_topology: 1\ninclude: " << kConfig << "\n" << extra;
    return p;
  }

  /// Checks that `prefix`'s three outputs have the causal run's columns and sample times, in
  /// strictly increasing time, with a finite value wherever the causal run has one.
  static void expect_like_causal(const std::string& prefix) {
    const fs::path c = *dir_ / "causal", o = *dir_ / prefix;
    const auto ce = lines_of(c.string() + "_estimates.csv");
    const auto oe = lines_of(o.string() + "_estimates.csv");
    ASSERT_GT(ce.size(), 1000u);  // 15 s at 100 Hz
    ASSERT_EQ(oe.size(), ce.size());
    EXPECT_EQ(oe.front(), ce.front());  // the header: same columns, same order
    double t_prev = -1e300;
    std::size_t causal_finite = 0, finite_in_both = 0;
    for (std::size_t i = 1; i < ce.size(); ++i) {
      const auto cc = split(ce[i], ','), oc = split(oe[i], ',');
      ASSERT_EQ(oc.size(), cc.size()) << "row " << i;
      ASSERT_EQ(oc[0], cc[0]) << "row " << i;  // the same sample time
      const double t = std::stod(oc[0]);
      ASSERT_GT(t, t_prev) << "row " << i << " is not after the one before";
      t_prev = t;
      for (std::size_t k = 1; k < cc.size(); ++k) {
        char* end = nullptr;
        const double cv = std::strtod(cc[k].c_str(), &end);
        if (end == cc[k].c_str() || !std::isfinite(cv)) continue;  // root name, nan
        ++causal_finite;
        if (std::isfinite(std::strtod(oc[k].c_str(), nullptr))) ++finite_in_both;
      }
    }
    EXPECT_GT(causal_finite, 0u);
    EXPECT_EQ(finite_in_both, causal_finite);
    for (const char* ext : {".mot", ".sto"}) {
      const auto cm = lines_of(c.string() + ext), om = lines_of(o.string() + ext);
      ASSERT_EQ(om.size(), cm.size()) << ext;
      std::size_t header = 0;
      while (header < cm.size() && cm[header] != "endheader") ++header;
      ASSERT_LT(header + 1, cm.size()) << ext << ": no endheader";
      EXPECT_EQ(om[header + 1], cm[header + 1]) << ext << ": the column line";
      for (std::size_t i = header + 2; i < cm.size(); ++i)
        ASSERT_EQ(split(om[i], '\t')[0], split(cm[i], '\t')[0]) << ext << " row " << i;
    }
  }

  static fs::path* dir_;
};

fs::path* OfflineCli::dir_ = nullptr;

TEST_F(OfflineCli, OfflineRunWritesTheCausalOutputsColumnsAndTimesInOrder) {
  const Result causal = run(run_walk("causal", ""));
  ASSERT_EQ(causal.rc, 0) << causal.output;
  EXPECT_EQ(causal.output.find("(offline)"), std::string::npos) << causal.output;
  const Result offline = run(run_walk("offline", "--offline"));
  ASSERT_EQ(offline.rc, 0) << offline.output;
  EXPECT_NE(offline.output.find("samples (offline)"), std::string::npos) << offline.output;
  expect_like_causal("offline");
}

TEST_F(OfflineCli, FixedLagRunWritesTheCausalOutputsColumnsAndTimesInOrder) {
  ASSERT_EQ(run(run_walk("causal", "")).rc, 0);
  const Result lag = run(run_walk("lag", "--lag 0.2"));
  ASSERT_EQ(lag.rc, 0) << lag.output;
  EXPECT_NE(lag.output.find("samples (fixed lag 0.2 s)"), std::string::npos) << lag.output;
  expect_like_causal("lag");
}

TEST_F(OfflineCli, LagNotAboveZeroIsAParameterErrorNamingTheFlag) {
  for (const char* value : {"--lag 0", "--lag=-0.5", "--lag=nan", "--lag 61"}) {
    const Result r = run(run_walk("never_lag", value));
    EXPECT_EQ(r.rc, 1) << value << ": " << r.output;
    EXPECT_NE(r.output.find("--lag must be a window of more than 0 and at most 60 seconds"),
              std::string::npos)
        << value << ": " << r.output;
    EXPECT_FALSE(fs::exists(*dir_ / "never_lag_estimates.csv")) << value;
  }
}

TEST_F(OfflineCli, ContradictingEstimationFlagsAreRefused) {
  const Result both = run(run_walk("never_both", "--offline --lag 0.2"));
  EXPECT_EQ(both.rc, 1) << both.output;
  EXPECT_NE(both.output.find("--lag asks for fixed-lag estimation"), std::string::npos)
      << both.output;
  const Result mode = run(run_walk("never_mode", "--mode ofline"));
  EXPECT_EQ(mode.rc, 1) << mode.output;
  EXPECT_NE(mode.output.find("--mode must be causal, offline or fixed_lag, got 'ofline': did "
                             "you mean 'offline'?"),
            std::string::npos)
      << mode.output;
}

TEST_F(OfflineCli, BadModeInATopologyNamesItsFileAndLine) {
  // Line 3 of the file (after the version and the include).
  const fs::path t = topology("bad_mode.yaml", "mode: ofline\n");
  const Result r = run(run_walk("never_topology", "", t.string()));
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("mode must be causal, offline or fixed_lag, got 'ofline': did you "
                          "mean 'offline'? (" +
                          t.string() + ":3"),
            std::string::npos)
      << r.output;
  const fs::path lag = topology("bad_lag.yaml", "mode: fixed_lag\nlag_s: 0\n");
  const Result rl = run(run_walk("never_topology", "", lag.string()));
  EXPECT_EQ(rl.rc, 1) << rl.output;
  EXPECT_NE(rl.output.find("lag_s (the fixed-lag window) must be > 0 and at most 60 s, got '0' (" +
                           lag.string() + ":4"),
            std::string::npos)
      << rl.output;
  const Result set = run(run_walk("never_topology", "--set mode=smooth"));
  EXPECT_EQ(set.rc, 1) << set.output;
  EXPECT_NE(set.output.find("got 'smooth' (--set mode=smooth)"), std::string::npos) << set.output;
}

TEST_F(OfflineCli, TopologyModeChoosesTheEstimationAndTheFlagsOverrideIt) {
  const fs::path t = topology("offline.yaml", "mode: offline\n");
  const Result r = run(run_walk("topology_offline", "", t.string()));
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("samples (offline)"), std::string::npos) << r.output;
  const Result causal = run(run_walk("topology_causal", "--mode causal", t.string()));
  ASSERT_EQ(causal.rc, 0) << causal.output;
  EXPECT_EQ(causal.output.find("(offline)"), std::string::npos) << causal.output;
  const Result set = run(run_walk("set_lag", "--set mode=fixed_lag --set lag_s=0.3"));
  ASSERT_EQ(set.rc, 0) << set.output;
  EXPECT_NE(set.output.find("samples (fixed lag 0.3 s)"), std::string::npos) << set.output;
}

TEST_F(OfflineCli, CompareVariantWithModeOfflineIsScoredAsItsOwnVariant) {
  const fs::path out = *dir_ / "cmp";
  const Result r =
      run(kExe + " compare --no-report -j 1 --variant causal=" + kConfig +
          " --variant smooth=" + kConfig + ",mode=offline --variant lag=" + kConfig +
          ",mode=fixed_lag,lag_s=0.2 --recording " + walk() + " --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const auto metrics = lines_of(out / "metrics.csv");
  const auto cost = lines_of(out / "cost.csv");
  ASSERT_GT(metrics.size(), 1u);
  ASSERT_EQ(cost.size(), 4u);  // the header and one row per variant
  for (const std::string variant : {"causal", "smooth", "lag"}) {
    std::size_t rows = 0;
    for (std::size_t i = 1; i < metrics.size(); ++i) rows += split(metrics[i], ',')[1] == variant;
    EXPECT_EQ(rows, (metrics.size() - 1) / 3) << variant;
    std::size_t cost_rows = 0;
    for (std::size_t i = 1; i < cost.size(); ++i) cost_rows += split(cost[i], ',')[1] == variant;
    EXPECT_EQ(cost_rows, 1u) << variant;
  }
}

}  // namespace
