#include "kinfuse/errors.hpp"
#include "kinfuse_switching/policies.hpp"

namespace kinfuse::switching {
namespace {
constexpr const char* kOwner = "switching policy toe_off";
constexpr const char* kMostLoaded = "most_loaded";
}  // namespace

ToeOffPolicy::ToeOffPolicy(const Params& params)
    : monitor_(params, kOwner), initial_root_(params.get_string("initial_root")) {}

std::vector<ParamSpec> ToeOffPolicy::parameters() {
  std::vector<ParamSpec> specs = LoadMonitor::parameters();
  specs.push_back(param_string("initial_root", kMostLoaded, {},
                               "root at the first step: a candidate name, or most_loaded"));
  return specs;
}

void ToeOffPolicy::configure(const std::vector<std::string>& candidates, double body_weight_n) {
  if (candidates.empty()) {
    throw ParameterError("initial_root", std::string(kOwner) + ": no root candidates");
  }
  initial_index_ = -1;
  if (initial_root_ != kMostLoaded) {
    initial_index_ = find_candidate(candidates, initial_root_);
    if (initial_index_ < 0) {
      std::string known;
      for (const auto& c : candidates) known += (known.empty() ? "" : ", ") + c;
      throw ParameterError("initial_root", std::string(kOwner) + ": parameter 'initial_root' is '" +
                                               initial_root_ +
                                               "', which is neither most_loaded nor a root "
                                               "candidate (" +
                                               known + ")");
    }
  }
  monitor_.configure(candidates.size(), body_weight_n);
  root_ = 0;
  started_ = false;
}

RootDecision ToeOffPolicy::update(double /*t*/, std::span<const double> loads) {
  monitor_.update(loads);
  RootDecision decision;
  if (!started_) {
    started_ = true;
    const int most = monitor_.most_loaded();
    root_ = initial_index_ >= 0 ? initial_index_ : (most >= 0 ? most : 0);
  } else if (!monitor_.loaded(static_cast<std::size_t>(root_))) {
    // The root went from stance to swing (the rear leg's toe-off) or is still unloaded: hand the
    // root to the loaded candidate (the front foot), if there is one.
    const int next = monitor_.most_loaded(root_);
    if (next >= 0) {
      root_ = next;
      decision.switched = true;
    }
  }
  decision.root = root_;
  decision.no_load = monitor_.no_load();
  return decision;
}

}  // namespace kinfuse::switching
