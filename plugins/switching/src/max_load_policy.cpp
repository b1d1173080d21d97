#include <cmath>

#include "kinfuse/errors.hpp"
#include "kinfuse_switching/policies.hpp"

namespace kinfuse::switching {
namespace {
constexpr const char* kOwner = "switching policy max_load";
}  // namespace

MaxLoadPolicy::MaxLoadPolicy(const Params& params)
    : monitor_(params, kOwner), hysteresis_(params.get_double("hysteresis")) {}

std::vector<ParamSpec> MaxLoadPolicy::parameters() {
  std::vector<ParamSpec> specs = LoadMonitor::parameters();
  specs.push_back(param_double("hysteresis", 0.1, "BW", 0.0, 2.0,
                               "fraction of body weight by which another foot must carry more "
                               "than the root to take over"));
  return specs;
}

void MaxLoadPolicy::configure(const std::vector<std::string>& candidates, double body_weight_n) {
  if (candidates.empty()) {
    throw ParameterError("hysteresis", std::string(kOwner) + ": no root candidates");
  }
  monitor_.configure(candidates.size(), body_weight_n);
  root_ = 0;
  started_ = false;
}

RootDecision MaxLoadPolicy::update(double /*t*/, std::span<const double> loads) {
  monitor_.update(loads);
  RootDecision decision;
  if (!started_) {
    started_ = true;
    const int most = monitor_.most_loaded();
    root_ = most >= 0 ? most : 0;
  } else {
    const int best = monitor_.most_loaded(root_);
    if (best >= 0) {
      const double root_load = monitor_.load(static_cast<std::size_t>(root_));
      const double margin = hysteresis_ * monitor_.body_weight();
      if (monitor_.load(static_cast<std::size_t>(best)) >
          (std::isfinite(root_load) ? root_load : 0.0) + margin) {
        root_ = best;
        decision.switched = true;
      }
    }
  }
  decision.root = root_;
  decision.no_load = monitor_.no_load();
  return decision;
}

}  // namespace kinfuse::switching
