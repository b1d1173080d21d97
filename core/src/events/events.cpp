// Gait events from the insoles (events.hpp).
#include "kinfuse_core/events.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "../common/median.hpp"
#include "kinfuse/errors.hpp"

namespace kinfuse::core::events {

const char* to_string(GaitEventKind kind) {
  return kind == GaitEventKind::kHeelStrike ? "heel_strike" : "toe_off";
}

int side_of_name(std::string_view name) {
  if (name.rfind("r_", 0) == 0 || name.find("right") != std::string_view::npos) return 1;
  if (name.rfind("l_", 0) == 0 || name.find("left") != std::string_view::npos) return -1;
  return 0;
}

namespace {

double param_fraction(const RawParams& params, const char* key, double fallback) {
  for (const auto& [k, v] : params) {
    if (k != key) continue;
    try {
      std::size_t used = 0;
      const double x = std::stod(v.scalar, &used);
      if (used == v.scalar.size() && std::isfinite(x)) return x;
    } catch (const std::exception&) {
    }
    throw DataError("switching.params." + std::string(key) +
                    (v.where.empty() ? "" : " (" + v.where + ")") + ": '" + v.scalar +
                    "' is not a number (gait events use it as a fraction of body weight)");
  }
  return fallback;
}

}  // namespace

EventThresholds thresholds_of(const Topology& topology) {
  EventThresholds th;
  th.stance_on = param_fraction(topology.switching.params, "stance_on", th.stance_on);
  th.stance_off = param_fraction(topology.switching.params, "stance_off", th.stance_off);
  th.body_weight_n = topology.body_weight_n();
  return th;
}

std::vector<FootSource> feet_of(const Topology& topology, const RecordingLayout& layout) {
  std::vector<FootSource> feet;
  for (const SegmentSpec& s : topology.segments) {
    if (s.insole.empty()) continue;
    const auto it = std::find(layout.insole_sources.begin(), layout.insole_sources.end(), s.insole);
    if (it == layout.insole_sources.end()) continue;
    FootSource f;
    f.segment = s.name;
    f.insole = s.insole;
    f.insole_index = static_cast<int>(it - layout.insole_sources.begin());
    f.side = side_of_name(s.name);
    feet.push_back(f);
  }
  return feet;
}

std::vector<FootSource> feet_of(const Chain& chain, const RecordingLayout& layout) {
  std::vector<FootSource> feet = feet_of(chain.topology(), layout);
  for (std::size_t c : chain.imu_contact_candidates()) {
    FootSource f;
    f.segment = chain.segment_name(chain.root_candidate(c));
    f.side = side_of_name(f.segment);
    f.candidate = static_cast<int>(c);
    feet.push_back(f);
  }
  return feet;
}

GaitEventDetector::GaitEventDetector(std::vector<FootSource> feet, EventThresholds thresholds)
    : feet_(std::move(feet)), th_(thresholds) {
  estimate_weight_ = !(th_.body_weight_n > 0.0) || !std::isfinite(th_.body_weight_n);
  weight_ = estimate_weight_ ? kMissing : th_.body_weight_n;
  loaded_.assign(feet_.size(), 0);
  last_hs_.assign(feet_.size(), kMissing);
  last_to_.assign(feet_.size(), kMissing);
}

void GaitEventDetector::write(const ChainOutput& output) {
  for (std::size_t i = 0; i < feet_.size(); ++i) {
    const int c = feet_[i].candidate;
    if (c < 0 || static_cast<std::size_t>(c) >= output.contacts.size()) continue;
    const CandidateContact& k = output.contacts[static_cast<std::size_t>(c)];
    loaded_[i] = k.in_contact ? 1 : 0;
    for (int e = 0; e < 2; ++e) {
      const double t = e == 0 ? k.heel_strike_t : k.toe_off_t;
      double& last = e == 0 ? last_hs_[i] : last_to_[i];
      if (!std::isfinite(t) || t == last) continue;
      last = t;
      const GaitEvent ev{t, i, e == 0 ? GaitEventKind::kHeelStrike : GaitEventKind::kToeOff};
      const auto at =
          std::upper_bound(events_.begin(), events_.end(), ev,
                           [](const GaitEvent& a, const GaitEvent& b) { return a.t < b.t; });
      events_.insert(at, ev);
    }
  }
}

void GaitEventDetector::add(const Frame& frame) {
  if (frames_ == 0) t_first_ = frame.t;
  t_last_ = frame.t;
  double total = 0.0;
  bool any = false;
  for (const FootSource& f : feet_) {
    if (f.candidate >= 0) continue;
    const double force = frame.insoles[static_cast<std::size_t>(f.insole_index)].force;
    if (std::isfinite(force)) {
      total += force;
      any = true;
    }
  }
  if (estimate_weight_ && any && !(total <= weight_)) weight_ = total;
  const double on = th_.stance_on * weight_, off = th_.stance_off * weight_;
  for (std::size_t i = 0; i < feet_.size(); ++i) {
    if (feet_[i].candidate >= 0) continue;  // IMU contacts: write()
    const double force = frame.insoles[static_cast<std::size_t>(feet_[i].insole_index)].force;
    char now = 0;
    if (std::isfinite(force)) now = loaded_[i] ? (force < off ? 0 : 1) : (force > on ? 1 : 0);
    if (frames_ > 0 && now != loaded_[i])
      events_.push_back({frame.t, i, now ? GaitEventKind::kHeelStrike : GaitEventKind::kToeOff});
    loaded_[i] = now;
  }
  ++frames_;
}

std::vector<Stride> strides_of(const std::vector<GaitEvent>& events, std::size_t feet,
                               double t_from) {
  std::vector<Stride> out;
  for (std::size_t f = 0; f < feet; ++f) {
    std::vector<Stride> mine;
    double last_hs = kMissing, toe = kMissing;
    for (const GaitEvent& e : events) {
      if (e.foot != f) continue;
      if (e.kind == GaitEventKind::kToeOff) {
        if (std::isfinite(last_hs)) toe = e.t;
        continue;
      }
      if (std::isfinite(last_hs)) mine.push_back({f, last_hs, e.t, toe, false});
      last_hs = e.t;
      toe = kMissing;
    }
    std::vector<double> durations;
    for (const Stride& s : mine)
      if (s.t_begin >= t_from) durations.push_back(s.t_end - s.t_begin);
    const double med = median_of(durations);
    std::size_t after = 0;
    for (Stride& s : mine) {
      if (s.t_begin < t_from) continue;
      ++after;
      const double d = s.t_end - s.t_begin;
      s.steady = after > 2 && std::isfinite(s.t_toe_off) && std::abs(d - med) <= 0.15 * med;
    }
    out.insert(out.end(), mine.begin(), mine.end());
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Stride& a, const Stride& b) { return a.t_begin < b.t_begin; });
  return out;
}

GaitParameters gait_parameters(const std::vector<GaitEvent>& events, std::size_t feet,
                               const std::vector<Stride>& strides) {
  GaitParameters g;
  g.stance_pct.assign(feet, kMissing);
  g.strides_per_foot.assign(feet, 0);
  // Loaded intervals per foot, for the double support.
  std::vector<std::vector<std::pair<double, double>>> loaded(feet);
  {
    std::vector<double> since(feet, kMissing);
    for (const GaitEvent& e : events) {
      if (e.kind == GaitEventKind::kHeelStrike) {
        since[e.foot] = e.t;
      } else if (std::isfinite(since[e.foot])) {
        loaded[e.foot].push_back({since[e.foot], e.t});
        since[e.foot] = kMissing;
      }
    }
  }
  auto overlap_with_other = [&](std::size_t foot, double a, double b) {
    // Time in [a, b) where this foot and at least one other foot are loaded.
    double sum = 0.0;
    for (const auto& [ma, mb] : loaded[foot]) {
      const double lo = std::max(a, ma), hi = std::min(b, mb);
      if (hi <= lo) continue;
      std::vector<std::pair<double, double>> parts;
      for (std::size_t o = 0; o < feet; ++o) {
        if (o == foot) continue;
        for (const auto& [oa, ob] : loaded[o]) {
          const double l2 = std::max(lo, oa), h2 = std::min(hi, ob);
          if (h2 > l2) parts.push_back({l2, h2});
        }
      }
      std::sort(parts.begin(), parts.end());
      double cur_a = kMissing, cur_b = kMissing;
      for (const auto& [pa, pb] : parts) {
        if (!std::isfinite(cur_a) || pa > cur_b) {
          if (std::isfinite(cur_a)) sum += cur_b - cur_a;
          cur_a = pa;
          cur_b = pb;
        } else {
          cur_b = std::max(cur_b, pb);
        }
      }
      if (std::isfinite(cur_a)) sum += cur_b - cur_a;
    }
    return sum;
  };
  double sum_t = 0.0, sum_tt = 0.0, sum_ds = 0.0;
  std::vector<double> stance_sum(feet, 0.0);
  for (const Stride& s : strides) {
    if (!s.steady) continue;
    const double d = s.t_end - s.t_begin;
    ++g.strides;
    ++g.strides_per_foot[s.foot];
    sum_t += d;
    sum_tt += d * d;
    stance_sum[s.foot] += 100.0 * (s.t_toe_off - s.t_begin) / d;
    sum_ds += 100.0 * overlap_with_other(s.foot, s.t_begin, s.t_end) / d;
  }
  if (g.strides == 0) return g;
  const double n = static_cast<double>(g.strides);
  g.stride_time_s = sum_t / n;
  g.stride_time_sd_s =
      g.strides > 1
          ? std::sqrt(std::max(0.0, (sum_tt - n * g.stride_time_s * g.stride_time_s) / (n - 1.0)))
          : kMissing;
  g.cadence_steps_min = 120.0 / g.stride_time_s;
  for (std::size_t f = 0; f < feet; ++f)
    if (g.strides_per_foot[f] > 0)
      g.stance_pct[f] = stance_sum[f] / static_cast<double>(g.strides_per_foot[f]);
  g.double_support_pct = feet > 1 ? sum_ds / n : kMissing;
  return g;
}

}  // namespace kinfuse::core::events
