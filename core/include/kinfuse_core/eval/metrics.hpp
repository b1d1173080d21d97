// Error metrics of the paper's evaluation (section 3; method notes section 5): absolute error
// with median, quartiles and 1.5-IQR whiskers over 1-minute windows at minutes 1, 5, 10 and 15
// and over the whole trial, RMSE, Pearson's r between estimated and reference trajectories, and
// the drift of the absolute error in degrees per minute.
//
// Every function skips samples where the estimate, the reference or the time is not finite
// (NaN marks a missing reference sample), so callers never filter by hand.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace kinfuse::core::eval {

/// Box-plot statistics of a sample (paper Figs 5, 7, 9): quartiles by linear interpolation
/// between order statistics (R's type 7, position (n-1)p); whiskers at the furthest sample
/// still within 1.5 IQR of the box. All NaN when n == 0.
struct BoxStats {
  std::size_t n = 0;  ///< number of finite samples
  double median = 0.0;
  double q1 = 0.0;          ///< 25th percentile
  double q3 = 0.0;          ///< 75th percentile
  double whisker_lo = 0.0;  ///< smallest sample >= q1 - 1.5 (q3 - q1)
  double whisker_hi = 0.0;  ///< largest sample <= q3 + 1.5 (q3 - q1)
};

/// The p-quantile (0 <= p <= 1) of already sorted finite values, type 7; NaN if empty.
double quantile_sorted(std::span<const double> sorted, double p);

/// Box-plot statistics of the finite entries of `values`.
BoxStats box_stats(std::span<const double> values);

/// Root mean square of the finite entries of `errors`; NaN if none.
double rmse(std::span<const double> errors);

/// Pearson's correlation coefficient between x and y over the pairs where both are finite;
/// NaN if fewer than 2 pairs or either has zero variance. x and y must have the same length.
double pearson_r(std::span<const double> x, std::span<const double> y);

/// Least-squares slope of `values` against time `t_s` (seconds), in units per minute, over the
/// pairs where both are finite; NaN if fewer than 2 pairs or all at one time.
double drift_slope_per_minute(std::span<const double> t_s, std::span<const double> values);

/// Difference a - b of two angles in degrees, wrapped into (-180, 180].
double wrap_angle_difference_deg(double a_deg, double b_deg);

/// A time window of a trial, [t_begin, t_end) in seconds on the recording's own clock.
struct Window {
  std::string label;  ///< "min1", "min5", "min10", "min15" or "all"
  double t_begin = 0.0;
  double t_end = 0.0;
};

/// The paper's windows for a trial whose samples run from t_first to t_last (seconds): the 1st,
/// 5th, 10th and 15th minute counted from t_first ([60(m-1), 60m) s after it) and "all".
/// A minute that starts after t_last is left out (a short trial has fewer windows).
std::vector<Window> paper_windows(double t_first, double t_last);

/// The scores of one signal in one window.
struct WindowScore {
  std::string window;             ///< Window::label
  BoxStats abs_error;             ///< of |est - ref|
  double rmse = 0.0;              ///< of est - ref
  double r = 0.0;                 ///< Pearson's r between est and ref in the window
  double drift_per_minute = 0.0;  ///< slope of |est - ref| against time, units per minute
};

/// Scores a signal error series in each window. `error` is est - ref (NaN where either is
/// missing); `est` and `ref` feed Pearson's r (pass empty spans when r does not apply, e.g. for
/// an orientation error: r is then NaN). All spans have the length of `t_s`.
std::vector<WindowScore> score_windows(std::span<const double> t_s, std::span<const double> error,
                                       std::span<const double> est, std::span<const double> ref,
                                       const std::vector<Window>& windows);

/// est - ref for joint angles in degrees, wrapped into (-180, 180], NaN where either is missing.
std::vector<double> angle_errors_deg(std::span<const double> est_deg,
                                     std::span<const double> ref_deg);

}  // namespace kinfuse::core::eval
