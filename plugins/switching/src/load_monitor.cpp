#include <cmath>
#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse_switching/policies.hpp"

namespace kinfuse::switching {

LoadMonitor::LoadMonitor(double stance_on, double stance_off, std::string owner)
    : stance_on_(stance_on), stance_off_(stance_off), owner_(std::move(owner)) {
  if (!(stance_off_ >= 0.0) || !(stance_on_ > stance_off_)) {
    throw ParameterError("stance_off", owner_ + ": parameter 'stance_off' (" +
                                           std::to_string(stance_off_) +
                                           ") must be >= 0 and below 'stance_on' (" +
                                           std::to_string(stance_on_) + ") for the hysteresis");
  }
}

LoadMonitor::LoadMonitor(const Params& params, std::string owner)
    : LoadMonitor(params.get_double("stance_on"), params.get_double("stance_off"),
                  std::move(owner)) {}

std::vector<ParamSpec> LoadMonitor::parameters() {
  return {
      param_double("stance_on", 0.05, "BW", 0.0, 1.0,
                   "fraction of body weight above which a foot becomes loaded (stance)"),
      param_double("stance_off", 0.02, "BW", 0.0, 1.0,
                   "fraction of body weight below which a loaded foot becomes unloaded (swing)"),
  };
}

void LoadMonitor::configure(std::size_t count, double body_weight_n) {
  estimate_weight_ = !(body_weight_n > 0.0) || !std::isfinite(body_weight_n);
  body_weight_ = estimate_weight_ ? kMissing : body_weight_n;
  sensor_seen_ = false;
  loaded_.assign(count, 0);
  loads_.assign(count, kMissing);
}

void LoadMonitor::update(std::span<const double> loads) {
  if (loads.size() != loaded_.size()) {
    throw UsageError(owner_ + ": update() got " + std::to_string(loads.size()) + " loads for " +
                     std::to_string(loaded_.size()) +
                     " candidates (configure() first, one load per candidate)");
  }
  double total = 0.0;
  bool any_finite = false;
  for (std::size_t i = 0; i < loads.size(); ++i) {
    loads_[i] = loads[i];
    if (std::isfinite(loads[i])) {
      total += loads[i];
      any_finite = true;
    }
  }
  sensor_seen_ = sensor_seen_ || any_finite;
  // Body weight estimate: running maximum of the total load (see the header).
  if (estimate_weight_ && any_finite && !(total <= body_weight_)) body_weight_ = total;

  const double on = stance_on_ * body_weight_;
  const double off = stance_off_ * body_weight_;
  for (std::size_t i = 0; i < loads.size(); ++i) {
    const double f = loads[i];
    if (!std::isfinite(f)) {
      loaded_[i] = 0;  // no sensor or missing sample: not known to be loaded
    } else if (loaded_[i] != 0) {
      loaded_[i] = f < off ? 0 : 1;  // stance -> swing below stance_off
    } else {
      loaded_[i] = f > on ? 1 : 0;  // swing -> stance above stance_on
    }
  }
}

bool LoadMonitor::any_loaded() const {
  for (char l : loaded_) {
    if (l != 0) return true;
  }
  return false;
}

int LoadMonitor::most_loaded(int except) const {
  int best = -1;
  for (std::size_t i = 0; i < loaded_.size(); ++i) {
    const int index = static_cast<int>(i);
    if (index == except || loaded_[i] == 0) continue;
    if (best < 0 || loads_[i] > loads_[static_cast<std::size_t>(best)]) best = index;
  }
  return best;
}

int find_candidate(const std::vector<std::string>& candidates, const std::string& name) {
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (candidates[i] == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace kinfuse::switching
