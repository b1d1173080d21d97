// The evaluation metrics on hand-made signals whose answers are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "kinfuse_core/eval/metrics.hpp"

namespace kinfuse::core::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 100 Hz time base of `seconds` length starting at t0.
std::vector<double> time_base(double seconds, double t0 = 0.0, double rate = 100.0) {
  std::vector<double> t;
  for (int i = 0; t0 + i / rate < t0 + seconds; ++i) t.push_back(t0 + i / rate);
  return t;
}

// A gait-like knee flexion curve, degrees.
double knee_like(double t) {
  return 30.0 + 25.0 * std::sin(2.0 * M_PI * t / 1.1) + 8.0 * std::sin(4.0 * M_PI * t / 1.1);
}

const WindowScore& find_window(const std::vector<WindowScore>& scores, const std::string& label) {
  for (const auto& s : scores)
    if (s.window == label) return s;
  throw std::runtime_error("no window " + label);
}

TEST(EvalQuantile, LinearInterpolationBetweenOrderStatistics) {
  const std::vector<double> s{1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(quantile_sorted(s, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile_sorted(s, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(quantile_sorted(s, 0.75), 3.25);
  EXPECT_DOUBLE_EQ(quantile_sorted(s, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile_sorted(s, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(quantile_sorted(std::vector<double>{}, 0.5)));
}

TEST(EvalBoxStats, WhiskersStopAtFurthestSampleWithinOneAndAHalfIqr) {
  // 1..9 plus an outlier 100: q1 = 3.25, q3 = 7.75, IQR 4.5, upper fence 14.5 -> whisker 9.
  std::vector<double> v{5, 1, 9, 2, 8, 3, 7, 4, 6, 100, kNaN};
  const BoxStats b = box_stats(v);
  EXPECT_EQ(b.n, 10u);
  EXPECT_DOUBLE_EQ(b.median, 5.5);
  EXPECT_DOUBLE_EQ(b.q1, 3.25);
  EXPECT_DOUBLE_EQ(b.q3, 7.75);
  EXPECT_DOUBLE_EQ(b.whisker_hi, 9.0);
  EXPECT_DOUBLE_EQ(b.whisker_lo, 1.0);
}

TEST(EvalBoxStats, EmptyInputGivesNaNAndZeroCount) {
  const BoxStats b = box_stats(std::vector<double>{kNaN, kNaN});
  EXPECT_EQ(b.n, 0u);
  EXPECT_TRUE(std::isnan(b.median));
  EXPECT_TRUE(std::isnan(b.whisker_hi));
}

TEST(EvalAngleScores, ConstantOffsetGivesThatOffsetAsMedianRmseAndNoDrift) {
  const auto t = time_base(16.0 * 60.0);
  std::vector<double> ref(t.size()), est(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ref[i] = knee_like(t[i]);
    est[i] = ref[i] + 2.5;
  }
  const auto err = angle_errors_deg(est, ref);
  const auto scores = score_windows(t, err, est, ref, paper_windows(t.front(), t.back()));
  ASSERT_EQ(scores.size(), 5u);  // min1 min5 min10 min15 all
  for (const auto& s : scores) {
    EXPECT_NEAR(s.abs_error.median, 2.5, 1e-9) << s.window;
    EXPECT_NEAR(s.abs_error.q1, 2.5, 1e-9) << s.window;
    EXPECT_NEAR(s.abs_error.q3, 2.5, 1e-9) << s.window;
    EXPECT_NEAR(s.rmse, 2.5, 1e-9) << s.window;
    EXPECT_NEAR(s.r, 1.0, 1e-12) << s.window;  // an offset does not change the shape
    EXPECT_NEAR(s.drift_per_minute, 0.0, 1e-9) << s.window;
  }
  EXPECT_EQ(find_window(scores, "min1").abs_error.n, 6000u);
  EXPECT_EQ(find_window(scores, "all").abs_error.n, t.size());
}

TEST(EvalAngleScores, LinearDriftGivesItsExactSlopeAndGrowingWindowMedians) {
  const auto t = time_base(15.0 * 60.0, 3.0);  // the clock need not start at zero
  const double slope = 0.2;                    // degrees per minute
  std::vector<double> ref(t.size()), est(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ref[i] = knee_like(t[i]);
    est[i] = ref[i] + 1.0 + slope * (t[i] - 3.0) / 60.0;
  }
  const auto err = angle_errors_deg(est, ref);
  const auto scores = score_windows(t, err, est, ref, paper_windows(t.front(), t.back()));
  for (const auto& s : scores) EXPECT_NEAR(s.drift_per_minute, slope, 1e-9) << s.window;
  // The minute-m window is centred at m - 0.5 minutes: median error 1 + 0.2 (m - 0.5).
  EXPECT_NEAR(find_window(scores, "min1").abs_error.median, 1.1, 1e-3);
  EXPECT_NEAR(find_window(scores, "min10").abs_error.median, 2.9, 1e-3);
  EXPECT_NEAR(find_window(scores, "min15").abs_error.median, 3.9, 1e-3);
  EXPECT_NEAR(drift_slope_per_minute(t, err), slope, 1e-9);
}

TEST(EvalPearson, ScaledAndShiftedCopyHasUnitCorrelation) {
  const auto t = time_base(30.0);
  std::vector<double> x(t.size()), y(t.size()), z(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    x[i] = knee_like(t[i]);
    y[i] = 0.6 * x[i] - 4.0;
    z[i] = -2.0 * x[i];
  }
  EXPECT_NEAR(pearson_r(x, y), 1.0, 1e-12);
  EXPECT_NEAR(pearson_r(x, z), -1.0, 1e-12);
}

TEST(EvalPearson, KnownValueOnSmallSampleAndNaNPairsSkipped) {
  // x = 1..5, y = [2, 4, 5, 4, 5]: r = 6 / sqrt(10 * 6) = 0.7745966692.
  const std::vector<double> x{1, 2, 3, kNaN, 4, 5};
  const std::vector<double> y{2, 4, 5, 7, 4, 5};
  EXPECT_NEAR(pearson_r(x, y), 6.0 / std::sqrt(60.0), 1e-12);
  EXPECT_TRUE(std::isnan(pearson_r(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3})));
}

TEST(EvalRmse, KnownValueSkippingMissingSamples) {
  EXPECT_NEAR(rmse(std::vector<double>{3.0, -4.0, kNaN}), std::sqrt(12.5), 1e-12);
  EXPECT_TRUE(std::isnan(rmse(std::vector<double>{kNaN})));
}

TEST(EvalAngleErrors, DifferencesWrapAcrossPlusMinus180) {
  EXPECT_NEAR(wrap_angle_difference_deg(179.0, -179.0), -2.0, 1e-12);
  EXPECT_NEAR(wrap_angle_difference_deg(-179.0, 179.0), 2.0, 1e-12);
  EXPECT_NEAR(wrap_angle_difference_deg(10.0, 370.0), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(wrap_angle_difference_deg(kNaN, 1.0)));
}

TEST(EvalWindows, ShortTrialHasOnlyTheMinutesItReaches) {
  const auto w = paper_windows(0.0, 299.99);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[0].label, "min1");
  EXPECT_DOUBLE_EQ(w[0].t_end, 60.0);
  EXPECT_EQ(w[1].label, "min5");
  EXPECT_DOUBLE_EQ(w[1].t_begin, 240.0);
  EXPECT_EQ(w[2].label, "all");
}

TEST(EvalAngleScores, MissingReferenceSamplesAreSkipped) {
  const auto t = time_base(60.0);
  std::vector<double> ref(t.size()), est(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ref[i] = (i % 3 == 0) ? kNaN : knee_like(t[i]);
    est[i] = knee_like(t[i]) - 1.5;
  }
  const auto err = angle_errors_deg(est, ref);
  const auto scores = score_windows(t, err, est, ref, paper_windows(t.front(), t.back()));
  const auto& all = find_window(scores, "all");
  EXPECT_EQ(all.abs_error.n, t.size() - (t.size() + 2) / 3);
  EXPECT_NEAR(all.abs_error.median, 1.5, 1e-9);
  EXPECT_NEAR(all.r, 1.0, 1e-12);
}

}  // namespace
}  // namespace kinfuse::core::eval
