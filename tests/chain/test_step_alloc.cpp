// Chain::step() allocates nothing: the 7-segment lower body of configs/lower_body_7.yaml
// (model_ekf, foot and rigid models, toe_off switching) stepped over synthetic frames with the
// global operator new counting calls (tests/support).
#include <gtest/gtest.h>

#include <cmath>

#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/topology.hpp"
#include "kinfuse_test/alloc_counter.hpp"

namespace kinfuse::core {
namespace {

/// Steps the 7-segment chain with `overrides` over 500 synthetic frames; expects no allocation.
void expect_steps_allocate_nothing(const std::vector<std::string>& overrides) {
  TopologyRequest req;
  req.topology = std::string(KINFUSE_SOURCE_DIR) + "/configs/lower_body_7.yaml";
  req.overrides = overrides;
  const Topology topology = assemble_topology(req);
  RecordingLayout layout;
  for (const auto& s : topology.segments) layout.imu_sources.push_back(s.imu);
  layout.insole_sources = {"r_insole", "l_insole"};
  PluginLoader loader(PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR}));
  Chain chain(topology, layout, loader, "synthetic");
  Frame f;
  f.resize_for(layout);
  auto fill = [&](int i) {
    f.t = 0.01 * i;
    for (std::size_t k = 0; k < f.imus.size(); ++k) {
      const double ph = 2.0 * M_PI * f.t + 0.7 * static_cast<double>(k);
      const Quat q(Eigen::AngleAxisd(0.4 * std::sin(ph), Vec3::UnitZ()));
      f.imus[k].gyr = Vec3(0.05, 0.02, 2.5 * std::cos(ph));
      f.imus[k].acc = rotate_inverse(q, Vec3(0.5 * std::sin(ph), kGravity, 0.0));
      f.imus[k].mag = rotate_inverse(q, Vec3(20.0, -40.0, 2.0));
      if (i % 50 == 7) f.imus[k].acc.x() = kMissing;  // missing samples on the way
    }
    for (std::size_t k = 0; k < 2; ++k) {
      f.insoles[k].force = std::max(0.0, 800.0 * std::sin(M_PI * f.t + M_PI * k));
      f.insoles[k].cop = Vec3(0.05, -0.07, 0.0);
    }
  };
  fill(0);
  StillAccumulator still = chain.make_still_accumulator();
  still.add(f);
  chain.initialise(still.result(), -0.01);
  // The counter sees allocations made inside the host library (the test has teeth).
  long before = kinfuse::testing::allocation_count();
  { StillAccumulator allocates = chain.make_still_accumulator(); }
  ASSERT_GT(kinfuse::testing::allocation_count() - before, 0);
  std::size_t switches = 0;
  before = kinfuse::testing::allocation_count();
  for (int i = 1; i <= 500; ++i) {
    fill(i);
    if (chain.step(f).switched) ++switches;
  }
  EXPECT_EQ(kinfuse::testing::allocation_count() - before, 0);
  EXPECT_GE(switches, 2u);  // the walk order changed on the way (both roots were used)
}

TEST(StepAllocation, SevenSegmentChainStepAllocatesNothing) {
  expect_steps_allocate_nothing({});
}

TEST(StepAllocation, SevenSegmentChainStepWithAutomaticMagnetometersAllocatesNothing) {
  // `magnetometer: auto` on every segment: the field test and the covariance reads in the step.
  expect_steps_allocate_nothing({"*.magnetometer=auto"});
}

TEST(StepAllocation, SevenSegmentChainStepWithTheHeadingGaugeAllocatesNothing) {
  // Every magnetometer withheld and the common heading held to gyro integration.
  expect_steps_allocate_nothing({"*.magnetometer=off", "heading_gauge.mode=gyro"});
}

}  // namespace
}  // namespace kinfuse::core
