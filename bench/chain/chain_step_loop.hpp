// The chain-step benchmark loop shared by bench_chain and bench_chain_constraints: synthetic
// gait-like frames at 100 Hz and one configs/lower_body_7.yaml chain stepped through them.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::bench {

/// `count` synthetic gait-like samples at 100 Hz: swinging segments, alternating foot loads.
inline std::vector<Frame> synthetic_frames(const RecordingLayout& layout, std::size_t count) {
  std::vector<Frame> frames(count);
  for (std::size_t i = 0; i < count; ++i) {
    Frame& f = frames[i];
    f.resize_for(layout);
    f.t = 0.01 * static_cast<double>(i);
    for (std::size_t k = 0; k < f.imus.size(); ++k) {
      const double ph = 2.0 * M_PI * f.t + 0.7 * static_cast<double>(k);
      const Quat q(Eigen::AngleAxisd(0.4 * std::sin(ph), Vec3::UnitZ()));
      f.imus[k].gyr = Vec3(0.05 * std::cos(ph), 0.02, 0.4 * 2.0 * M_PI * std::cos(ph));
      f.imus[k].acc = rotate_inverse(q, Vec3(0.5 * std::sin(ph), kGravity, 0.0));
      f.imus[k].mag = rotate_inverse(q, Vec3(20.0, -40.0, 2.0));
    }
    for (std::size_t k = 0; k < f.insoles.size(); ++k) {
      const double ph = M_PI * f.t + M_PI * static_cast<double>(k);
      f.insoles[k].force = std::max(0.0, 800.0 * std::sin(ph));
      f.insoles[k].cop = Vec3(0.05 + 0.1 * std::sin(ph), -0.07, 0.0);
    }
  }
  return frames;
}

/// Times chain steps of configs/lower_body_7.yaml with `overrides` applied, cycling through
/// 20 s of synthetic frames (time kept increasing across cycles). Without `insoles` the
/// recording has no insole streams (the feet's contacts then come from their IMUs).
inline void run_chain_steps(benchmark::State& state, std::vector<std::string> overrides,
                            bool insoles = true) {
  core::TopologyRequest req;
  req.topology = std::string(KINFUSE_SOURCE_DIR) + "/configs/lower_body_7.yaml";
  req.overrides = std::move(overrides);
  const core::Topology topology = core::assemble_topology(req);
  RecordingLayout layout;
  for (const auto& s : topology.segments) layout.imu_sources.push_back(s.imu);
  if (insoles) layout.insole_sources = {"r_insole", "l_insole"};
  core::PluginLoader loader(core::PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR}));
  core::Chain chain(topology, layout, loader, "synthetic");
  const std::vector<Frame> frames = synthetic_frames(layout, 2000);
  core::StillAccumulator still = chain.make_still_accumulator();
  still.add(frames[0]);
  chain.initialise(still.result(), -0.01);
  std::size_t i = 0;
  double t_offset = 0.0;
  Frame f = frames[0];
  for (auto _ : state) {
    const Frame& src = frames[i];
    f.t = src.t + t_offset;
    f.imus = src.imus;  // same sizes: element-wise copy, no allocation
    f.insoles = src.insoles;
    benchmark::DoNotOptimize(chain.step(f));
    if (++i == frames.size()) {
      i = 0;
      t_offset += 20.0;
    }
  }
}

}  // namespace kinfuse::bench
