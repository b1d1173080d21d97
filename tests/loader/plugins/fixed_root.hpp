// A minimal real SwitchingPolicy shared by the test plugin libraries: always the candidate named
// by the `root` parameter (or the first), flagged no_load when no candidate carries a load.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "kinfuse/errors.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kft {

class FixedRoot : public kinfuse::SwitchingPolicy {
 public:
  explicit FixedRoot(const kinfuse::Params& params) : root_name_(params.get_string("root")) {}

  static std::vector<kinfuse::ParamSpec> parameters() {
    return {kinfuse::param_string("root", "", {}, "candidate to use as root (empty: the first)")};
  }

  void configure(const std::vector<std::string>& candidates, double /*body_weight_n*/) override {
    root_ = 0;
    if (root_name_.empty()) return;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (candidates[i] == root_name_) {
        root_ = static_cast<int>(i);
        return;
      }
    }
    throw kinfuse::ParameterError("root", "root '" + root_name_ + "' is not a candidate");
  }

  kinfuse::RootDecision update(double /*t*/, std::span<const double> loads) override {
    kinfuse::RootDecision d;
    d.root = root_;
    d.no_load = true;
    for (double f : loads) d.no_load = d.no_load && !(std::isfinite(f) && f > 0.0);
    return d;
  }

 private:
  std::string root_name_;
  int root_ = 0;
};

}  // namespace kft
