// Streaming window scores and exact whole-trial box statistics (streaming.hpp).
#include "kinfuse_core/eval/streaming.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "kinfuse/errors.hpp"

namespace kinfuse::core::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kBins = 1024;
constexpr std::size_t kCollect = 4096;
}  // namespace

SpillFile::SpillFile(std::size_t columns) : columns_(columns) {
  file_ = std::tmpfile();
  if (!file_)
    throw DataError(std::string("eval: cannot create a temporary spill file: ") +
                    std::strerror(errno));
}

SpillFile::~SpillFile() {
  if (file_) std::fclose(file_);
}

void SpillFile::append(const double* row) {
  if (columns_ == 0) {
    ++rows_;
    return;
  }
  if (std::fwrite(row, sizeof(double), columns_, file_) != columns_)
    throw DataError(std::string("eval: cannot write the temporary spill file: ") +
                    std::strerror(errno));
  ++rows_;
}

void SpillFile::flush() const {
  if (std::fflush(file_) != 0)
    throw DataError(std::string("eval: cannot flush the temporary spill file: ") +
                    std::strerror(errno));
}

void SpillFile::seek_start() const {
  if (std::fseek(file_, 0, SEEK_SET) != 0)
    throw DataError(std::string("eval: cannot rewind the spill file: ") + std::strerror(errno));
}

void SpillFile::read_rows(double* out, std::size_t n) const {
  if (columns_ == 0) return;
  if (std::fread(out, sizeof(double), n * columns_, file_) != n * columns_)
    throw DataError("eval: the temporary spill file is shorter than written");
}

namespace {

// The exact order statistic of rank `rank` (0-based, among the finite values) of one column.
struct RankQuery {
  std::size_t column = 0;
  std::size_t rank = 0;
  double lo = 0.0, hi = 0.0;  // every candidate value lies in [lo, hi]
  std::size_t below = 0;      // finite values of the column < lo
  bool resolved = false;
  bool collect = false;  // few enough values in [lo, hi]: sort them
  double value = kNaN;
};

// Resolves every query by histogram passes, then one collecting pass.
void resolve(const SpillFile& spill, std::vector<RankQuery>& queries) {
  for (int pass = 0; pass < 64; ++pass) {
    std::vector<RankQuery*> open;
    for (auto& q : queries) {
      if (q.resolved || q.collect) continue;
      if (!(q.hi > q.lo)) {  // one value left
        q.value = q.lo;
        q.resolved = true;
        continue;
      }
      open.push_back(&q);
    }
    if (open.empty()) break;
    struct Bin {
      std::size_t n = 0;
      double min = std::numeric_limits<double>::infinity();
      double max = -std::numeric_limits<double>::infinity();
    };
    std::vector<Bin> bins(open.size() * kBins);
    spill.scan([&](const double* row) {
      for (std::size_t k = 0; k < open.size(); ++k) {
        const RankQuery& q = *open[k];
        const double v = row[q.column];
        if (!(v >= q.lo && v <= q.hi)) continue;
        auto b = static_cast<std::size_t>((v - q.lo) / (q.hi - q.lo) * static_cast<double>(kBins));
        b = std::min(b, kBins - 1);
        Bin& bin = bins[k * kBins + b];
        ++bin.n;
        bin.min = std::min(bin.min, v);
        bin.max = std::max(bin.max, v);
      }
    });
    for (std::size_t k = 0; k < open.size(); ++k) {
      RankQuery& q = *open[k];
      std::size_t cum = q.below;
      for (std::size_t b = 0; b < kBins; ++b) {
        const Bin& bin = bins[k * kBins + b];
        if (q.rank < cum + bin.n) {
          // Bins are monotone in the value: [bin.min, bin.max] holds exactly this bin's values.
          q.lo = bin.min;
          q.hi = bin.max;
          q.below = cum;
          if (bin.n <= kCollect) q.collect = true;
          break;
        }
        cum += bin.n;
      }
    }
  }
  std::vector<RankQuery*> collect;
  for (auto& q : queries)
    if (!q.resolved && q.collect) collect.push_back(&q);
  if (collect.empty()) return;
  std::vector<std::vector<double>> values(collect.size());
  spill.scan([&](const double* row) {
    for (std::size_t k = 0; k < collect.size(); ++k) {
      const double v = row[collect[k]->column];
      if (v >= collect[k]->lo && v <= collect[k]->hi) values[k].push_back(v);
    }
  });
  for (std::size_t k = 0; k < collect.size(); ++k) {
    auto& v = values[k];
    std::sort(v.begin(), v.end());
    RankQuery& q = *collect[k];
    q.value = v.at(q.rank - q.below);
    q.resolved = true;
  }
}

}  // namespace

std::vector<BoxStats> exact_box_stats(const SpillFile& spill) {
  const std::size_t c = spill.columns();
  std::vector<std::size_t> n(c, 0);
  std::vector<double> lo(c, std::numeric_limits<double>::infinity());
  std::vector<double> hi(c, -std::numeric_limits<double>::infinity());
  spill.scan([&](const double* row) {
    for (std::size_t i = 0; i < c; ++i) {
      const double v = row[i];
      if (!std::isfinite(v)) continue;
      ++n[i];
      lo[i] = std::min(lo[i], v);
      hi[i] = std::max(hi[i], v);
    }
  });
  // Quartiles and median: type 7, two order statistics each.
  const double ps[3] = {0.25, 0.5, 0.75};
  std::vector<RankQuery> queries;
  auto query = [&](std::size_t col, std::size_t rank) {
    RankQuery q;
    q.column = col;
    q.rank = rank;
    q.lo = lo[col];
    q.hi = hi[col];
    queries.push_back(q);
    return queries.size() - 1;
  };
  std::vector<std::array<std::size_t, 6>> at(c);
  for (std::size_t i = 0; i < c; ++i) {
    if (n[i] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const double pos = ps[k] * static_cast<double>(n[i] - 1);
      const auto l = static_cast<std::size_t>(std::floor(pos));
      at[i][2 * k] = query(i, l);
      at[i][2 * k + 1] = query(i, std::min(l + 1, n[i] - 1));
    }
  }
  resolve(spill, queries);
  std::vector<BoxStats> out(c);
  for (std::size_t i = 0; i < c; ++i) {
    BoxStats& b = out[i];
    b.n = n[i];
    if (n[i] == 0) {
      b.median = b.q1 = b.q3 = b.whisker_lo = b.whisker_hi = kNaN;
      continue;
    }
    double qv[3];
    for (int k = 0; k < 3; ++k) {
      const double pos = ps[k] * static_cast<double>(n[i] - 1);
      const double frac = pos - std::floor(pos);
      const double a = queries[at[i][2 * k]].value, bb = queries[at[i][2 * k + 1]].value;
      qv[k] = a + frac * (bb - a);  // as quantile_sorted()
    }
    b.q1 = qv[0];
    b.median = qv[1];
    b.q3 = qv[2];
  }
  // Whiskers: the smallest value >= q1 - 1.5 IQR and the largest <= q3 + 1.5 IQR.
  std::vector<double> fence_lo(c), fence_hi(c);
  std::vector<std::size_t> below_lo(c, 0), upto_hi(c, 0);
  for (std::size_t i = 0; i < c; ++i) {
    const double iqr = out[i].q3 - out[i].q1;
    fence_lo[i] = out[i].q1 - 1.5 * iqr;
    fence_hi[i] = out[i].q3 + 1.5 * iqr;
  }
  spill.scan([&](const double* row) {
    for (std::size_t i = 0; i < c; ++i) {
      const double v = row[i];
      if (!std::isfinite(v)) continue;
      if (v < fence_lo[i]) ++below_lo[i];
      if (v <= fence_hi[i]) ++upto_hi[i];
    }
  });
  queries.clear();
  std::vector<std::array<std::size_t, 2>> wq(c);
  for (std::size_t i = 0; i < c; ++i) {
    if (n[i] == 0) continue;
    wq[i][0] = query(i, std::min(below_lo[i], n[i] - 1));
    wq[i][1] = query(i, upto_hi[i] > 0 ? upto_hi[i] - 1 : 0);
  }
  resolve(spill, queries);
  for (std::size_t i = 0; i < c; ++i) {
    if (n[i] == 0) continue;
    out[i].whisker_lo = queries[wq[i][0]].value;
    out[i].whisker_hi = queries[wq[i][1]].value;
  }
  return out;
}

std::string window_label(std::size_t k, double length_s) {
  if (std::abs(length_s - 60.0) < 1e-9) return "min" + std::to_string(k + 1);
  auto fmt = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  return fmt(static_cast<double>(k) * length_s) + "-" + fmt(static_cast<double>(k + 1) * length_s) +
         "s";
}

WindowedScorer::WindowedScorer(std::size_t series, std::vector<bool> with_r, WindowPlan plan)
    : n_(series),
      with_r_(std::move(with_r)),
      plan_(plan),
      err_(series),
      est_(series),
      ref_(series),
      out_(series),
      all_(series),
      abs_spill_(series),
      row_(series) {
  if (with_r_.size() != n_) throw UsageError("eval::WindowedScorer: with_r has the wrong size");
  if (!(plan_.length_s > 0.0))
    throw DataError("eval: the window length must be > 0 s (got " + std::to_string(plan_.length_s) +
                    ")");
}

void WindowedScorer::close_window() {
  if (!open_) return;
  open_ = false;
  const double begin = plan_.t_start + static_cast<double>(window_) * plan_.length_s;
  const bool keep = window_ == 0 || (!t_.empty() && t_.back() - begin >= 0.5 * plan_.length_s);
  if (keep) {
    for (std::size_t i = 0; i < n_; ++i) {
      std::vector<double> abs_e(err_[i].size());
      for (std::size_t k = 0; k < abs_e.size(); ++k) abs_e[k] = std::abs(err_[i][k]);
      WindowScore s;
      s.window = window_label(window_, plan_.length_s);
      s.abs_error = box_stats(abs_e);
      s.rmse = rmse(err_[i]);
      s.r = with_r_[i] ? pearson_r(est_[i], ref_[i]) : kNaN;
      s.drift_per_minute = drift_slope_per_minute(t_, abs_e);
      out_[i].push_back(std::move(s));
    }
  }
  t_.clear();
  for (std::size_t i = 0; i < n_; ++i) {
    err_[i].clear();
    est_[i].clear();
    ref_[i].clear();
  }
}

void WindowedScorer::add(double t, const double* err, const double* est, const double* ref) {
  if (!(t >= plan_.t_start)) return;
  const auto k = static_cast<std::size_t>(std::floor((t - plan_.t_start) / plan_.length_s));
  if (open_ && k != window_) close_window();
  if (!open_) {
    window_ = k;
    open_ = true;
  }
  t_.push_back(t);
  for (std::size_t i = 0; i < n_; ++i) {
    const double e = err[i];
    err_[i].push_back(e);
    if (with_r_[i]) {
      est_[i].push_back(est[i]);
      ref_[i].push_back(ref[i]);
    }
    Moments& m = all_[i];
    const double a = std::abs(e);
    row_[i] = std::isfinite(e) ? a : kNaN;
    if (std::isfinite(e)) {
      m.sum_sq += e * e;
      ++m.n_e;
      // drift: co-moment of (t, |e|)
      ++m.n_d;
      const double dt = t - m.mt;
      m.mt += dt / static_cast<double>(m.n_d);
      const double da = a - m.ma;
      m.ma += da / static_cast<double>(m.n_d);
      m.ctt += dt * (t - m.mt);
      m.cta += dt * (a - m.ma);
    }
    if (with_r_[i] && std::isfinite(est[i]) && std::isfinite(ref[i])) {
      ++m.n_r;
      const double dx = est[i] - m.mx;
      m.mx += dx / static_cast<double>(m.n_r);
      const double dy = ref[i] - m.my;
      m.my += dy / static_cast<double>(m.n_r);
      m.cxx += dx * (est[i] - m.mx);
      m.cyy += dy * (ref[i] - m.my);
      m.cxy += dx * (ref[i] - m.my);
    }
  }
  abs_spill_.append(row_.data());
}

std::vector<std::vector<WindowScore>> WindowedScorer::finish() {
  close_window();
  const std::vector<BoxStats> boxes = exact_box_stats(abs_spill_);
  for (std::size_t i = 0; i < n_; ++i) {
    const Moments& m = all_[i];
    WindowScore s;
    s.window = "all";
    s.abs_error = boxes[i];
    s.rmse = m.n_e ? std::sqrt(m.sum_sq / static_cast<double>(m.n_e)) : kNaN;
    s.r = kNaN;
    if (with_r_[i] && m.n_r >= 2 && m.cxx > 0.0 && m.cyy > 0.0)
      s.r = std::clamp(m.cxy / std::sqrt(m.cxx * m.cyy), -1.0, 1.0);
    s.drift_per_minute = m.n_d >= 2 && m.ctt > 0.0 ? 60.0 * m.cta / m.ctt : kNaN;
    out_[i].push_back(std::move(s));
  }
  return std::move(out_);
}

}  // namespace kinfuse::core::eval
