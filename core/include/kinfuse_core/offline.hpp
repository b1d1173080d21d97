// Smoothed runs (offline and fixed-lag): a recording estimated from the samples after each
// instant too, by two-filter smoothing of a forward and a time-reversed pass
// (kinfuse/smoothing.hpp, docs/design/offline-smoother.md).
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/smoothing_options.hpp"

namespace kinfuse::core {

// EstimationMode, parse_estimation_mode(), to_string() and SmoothingOptions live in
// smoothing_options.hpp, so that the topology (Topology::smoothing) can carry them.

/// Builds a fresh chain of the same topology and layout (the backward pass needs its own filters).
using ChainFactory = std::function<std::unique_ptr<Chain>()>;

/// Runs an opened driver to its end like run_recording(), but smoothed as `smoothing` says
/// (kCausal: exactly run_recording()). Writes every output to `sink` in time order, after the
/// passes (offline) or L seconds late (fixed-lag). Filters without the Smoothable capability
/// (kinfuse/smoothing.hpp) stay causal; `notes` receives one line per such segment (and any other
/// note of the smoother). Same errors as run_recording().
RunSummary run_recording_smoothed(Chain& forward, const ChainFactory& make_chain,
                                  SensorDriver& driver, OutputSink& sink, const RunOptions& options,
                                  const SmoothingOptions& smoothing,
                                  std::vector<std::string>* notes);

}  // namespace kinfuse::core
