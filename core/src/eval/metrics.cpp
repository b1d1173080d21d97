// Error metrics of the paper's evaluation (section 3); see metrics.hpp.
#include "kinfuse_core/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kinfuse/errors.hpp"

namespace kinfuse::core::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> sorted_finite(std::span<const double> values) {
  std::vector<double> out;
  out.reserve(values.size());
  for (double v : values)
    if (std::isfinite(v)) out.push_back(v);
  std::sort(out.begin(), out.end());
  return out;
}

void require_same_length(std::size_t a, std::size_t b, const char* what) {
  if (a != b)
    throw UsageError(std::string("eval::") + what + ": inputs differ in length (" +
                     std::to_string(a) + " vs " + std::to_string(b) + ")");
}

}  // namespace

double quantile_sorted(std::span<const double> sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double pos = std::clamp(p, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

BoxStats box_stats(std::span<const double> values) {
  const std::vector<double> s = sorted_finite(values);
  BoxStats b;
  b.n = s.size();
  if (s.empty()) {
    b.median = b.q1 = b.q3 = b.whisker_lo = b.whisker_hi = kNaN;
    return b;
  }
  b.median = quantile_sorted(s, 0.5);
  b.q1 = quantile_sorted(s, 0.25);
  b.q3 = quantile_sorted(s, 0.75);
  const double iqr = b.q3 - b.q1;
  const double lo_fence = b.q1 - 1.5 * iqr;
  const double hi_fence = b.q3 + 1.5 * iqr;
  // Furthest samples still inside the fences (the box edges themselves always qualify when the
  // quartile coincides with a sample; otherwise the nearest sample inside).
  b.whisker_lo = *std::lower_bound(s.begin(), s.end(), lo_fence);
  b.whisker_hi = *(std::upper_bound(s.begin(), s.end(), hi_fence) - 1);
  return b;
}

double rmse(std::span<const double> errors) {
  double sum = 0.0;
  std::size_t n = 0;
  for (double e : errors) {
    if (!std::isfinite(e)) continue;
    sum += e * e;
    ++n;
  }
  return n == 0 ? kNaN : std::sqrt(sum / static_cast<double>(n));
}

double pearson_r(std::span<const double> x, std::span<const double> y) {
  require_same_length(x.size(), y.size(), "pearson_r");
  double sx = 0.0, sy = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    sx += x[i];
    sy += y[i];
    ++n;
  }
  if (n < 2) return kNaN;
  const double mx = sx / static_cast<double>(n);
  const double my = sy / static_cast<double>(n);
  double sxx = 0.0, syy = 0.0, sxy = 0.0;  // two-pass: no cancellation on large offsets
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const double dx = x[i] - mx;
    const double dy = y[i] - my;
    sxx += dx * dx;
    syy += dy * dy;
    sxy += dx * dy;
  }
  if (sxx <= 0.0 || syy <= 0.0) return kNaN;
  return std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
}

double drift_slope_per_minute(std::span<const double> t_s, std::span<const double> values) {
  require_same_length(t_s.size(), values.size(), "drift_slope_per_minute");
  double st = 0.0, sv = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s[i]) || !std::isfinite(values[i])) continue;
    st += t_s[i];
    sv += values[i];
    ++n;
  }
  if (n < 2) return kNaN;
  const double mt = st / static_cast<double>(n);
  const double mv = sv / static_cast<double>(n);
  double stt = 0.0, stv = 0.0;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s[i]) || !std::isfinite(values[i])) continue;
    const double dt = t_s[i] - mt;
    stt += dt * dt;
    stv += dt * (values[i] - mv);
  }
  if (stt <= 0.0) return kNaN;
  return 60.0 * stv / stt;  // units per second -> per minute
}

double wrap_angle_difference_deg(double a_deg, double b_deg) {
  if (!std::isfinite(a_deg) || !std::isfinite(b_deg)) return kNaN;
  double d = std::fmod(a_deg - b_deg, 360.0);  // in (-360, 360)
  if (d > 180.0) d -= 360.0;
  if (d <= -180.0) d += 360.0;
  return d;
}

std::vector<Window> paper_windows(double t_first, double t_last) {
  std::vector<Window> out;
  for (int minute : {1, 5, 10, 15}) {
    const double begin = t_first + 60.0 * (minute - 1);
    if (begin > t_last) continue;
    out.push_back({"min" + std::to_string(minute), begin, begin + 60.0});
  }
  out.push_back({"all", t_first, std::nextafter(t_last, std::numeric_limits<double>::infinity())});
  return out;
}

std::vector<double> angle_errors_deg(std::span<const double> est_deg,
                                     std::span<const double> ref_deg) {
  require_same_length(est_deg.size(), ref_deg.size(), "angle_errors_deg");
  std::vector<double> out(est_deg.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = wrap_angle_difference_deg(est_deg[i], ref_deg[i]);
  return out;
}

std::vector<WindowScore> score_windows(std::span<const double> t_s, std::span<const double> error,
                                       std::span<const double> est, std::span<const double> ref,
                                       const std::vector<Window>& windows) {
  require_same_length(t_s.size(), error.size(), "score_windows");
  const bool with_r = !est.empty() && !ref.empty();
  if (with_r) {
    require_same_length(t_s.size(), est.size(), "score_windows");
    require_same_length(t_s.size(), ref.size(), "score_windows");
  }
  std::vector<WindowScore> out;
  out.reserve(windows.size());
  for (const Window& w : windows) {
    // Samples are time-ordered: the window is one contiguous index range.
    const auto first =
        static_cast<std::size_t>(std::lower_bound(t_s.begin(), t_s.end(), w.t_begin) - t_s.begin());
    const auto last =
        static_cast<std::size_t>(std::lower_bound(t_s.begin(), t_s.end(), w.t_end) - t_s.begin());
    const std::size_t count = last - first;
    const auto t = t_s.subspan(first, count);
    const auto e = error.subspan(first, count);
    std::vector<double> abs_e(count);
    for (std::size_t i = 0; i < count; ++i) abs_e[i] = std::abs(e[i]);
    WindowScore s;
    s.window = w.label;
    s.abs_error = box_stats(abs_e);
    s.rmse = rmse(e);
    s.r = with_r ? pearson_r(est.subspan(first, count), ref.subspan(first, count)) : kNaN;
    s.drift_per_minute = drift_slope_per_minute(t, abs_e);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace kinfuse::core::eval
