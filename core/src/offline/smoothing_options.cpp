// The estimation modes' names (smoothing_options.hpp), apart from the smoother itself so that the
// topology reader needs nothing else of it.
#include "kinfuse_core/smoothing_options.hpp"

namespace kinfuse::core {

bool parse_estimation_mode(std::string_view text, EstimationMode* mode) {
  for (EstimationMode m :
       {EstimationMode::kCausal, EstimationMode::kOffline, EstimationMode::kFixedLag}) {
    if (text == to_string(m)) {
      if (mode) *mode = m;
      return true;
    }
  }
  return false;
}

const char* to_string(EstimationMode mode) {
  switch (mode) {
    case EstimationMode::kCausal:
      return "causal";
    case EstimationMode::kOffline:
      return "offline";
    case EstimationMode::kFixedLag:
      return "fixed_lag";
  }
  return "causal";
}

}  // namespace kinfuse::core
