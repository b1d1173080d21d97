// What a run asks of the estimation: causal, offline (the whole recording, forward and
// backward) or fixed-lag. Kept apart from offline.hpp so that the topology (topology.hpp, which
// the chain includes) can carry it; run_recording_smoothed() (offline.hpp) takes it.
#pragma once

#include <string_view>

namespace kinfuse::core {

/// How a run uses the recording: causal (sample k from samples 0..k: live use, the default),
/// offline (the whole recording, forward and backward), fixed_lag (sample k from 0..k+L).
enum class EstimationMode { kCausal, kOffline, kFixedLag };

/// "causal" / "offline" / "fixed_lag"; false for anything else.
bool parse_estimation_mode(std::string_view text, EstimationMode* mode);
const char* to_string(EstimationMode mode);

/// What a smoothed run is asked for (Topology::smoothing; `mode:` and `lag_s:` keys).
struct SmoothingOptions {
  EstimationMode mode = EstimationMode::kCausal;
  double lag_s = 0.2;  ///< kFixedLag: the window L, s (> 0)
};

}  // namespace kinfuse::core
