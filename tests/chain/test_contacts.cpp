// The shipped chain (configs/lower_body_7.yaml) with switching policy imu_stance on a recording
// without insoles: the feet's contacts come from their IMUs (analytic stance and swing signals,
// tests/switching/foot_motion.hpp), the root follows the foot on the ground, its contact point
// rolls from heel to forefoot, the chain says which contacts it used, and a step allocates
// nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../switching/foot_motion.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/topology.hpp"
#include "kinfuse_test/alloc_counter.hpp"

namespace kinfuse::core {
namespace {

struct Rig {
  Topology topology;
  RecordingLayout layout;
};

Rig shipped(bool insoles) {
  TopologyRequest req;
  req.topology = std::string(KINFUSE_SOURCE_DIR) + "/configs/lower_body_7.yaml";
  req.overrides = {"switching.policy=imu_stance"};
  Rig s{assemble_topology(req), {}};
  for (const auto& seg : s.topology.segments) s.layout.imu_sources.push_back(seg.imu);
  if (insoles) s.layout.insole_sources = {"r_insole", "l_insole"};
  return s;
}

/// Frame i: the feet from the analytic walk (right strikes at 0.5 + 1.2 k, left 0.6 s later),
/// every other IMU at rest upright.
void fill(const Rig& s, int i, Frame* f) {
  const test::FootStride right{1.2, 0.72, 0.5}, left{1.2, 0.72, 1.1};
  f->t = 0.01 * i;
  for (std::size_t k = 0; k < f->imus.size(); ++k) {
    const std::string& name = s.layout.imu_sources[k];
    ImuSample& x = f->imus[k];
    x.mag = Vec3(20.0, -40.0, 2.0);
    if (name == "r_foot" || name == "l_foot") {
      const test::FootSample m = test::foot_sample(name == "r_foot" ? right : left, f->t);
      x.gyr = m.gyr;
      x.acc = m.acc;
    } else {
      x.gyr = Vec3::Zero();
      x.acc = Vec3(0.0, kGravity, 0.0);
    }
  }
  for (InsoleSample& ins : f->insoles) ins.force = 300.0;
}

TEST(ImuContacts, ShippedChainWithoutInsolesRootsAtTheFootOnTheGroundFromItsImu) {
  const Rig s = shipped(false);
  PluginLoader loader(PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR}));
  Chain chain(s.topology, s.layout, loader, "bare.csv");
  ASSERT_EQ(chain.imu_contact_candidates().size(), 2u);
  const std::vector<std::string> notes = chain.fallback_notes();
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("contacts from the foot IMUs of r_foot, l_foot"), std::string::npos)
      << notes[0];
  Frame f;
  f.resize_for(s.layout);
  fill(s, 0, &f);
  StillAccumulator still = chain.make_still_accumulator();
  still.add(f);
  chain.initialise(still.result(), -0.01);
  const int r_foot = chain.find_segment("r_foot"), l_foot = chain.find_segment("l_foot");
  std::size_t switches = 0;
  double r1_min = 1e9, r1_max = -1e9;
  const long before = kinfuse::testing::allocation_count();
  for (int i = 1; i <= 1000; ++i) {
    fill(s, i, &f);
    const ChainOutput& out = chain.step(f);
    switches += out.switched ? 1 : 0;
    ASSERT_TRUE(out.root == r_foot || out.root == l_foot);
    ASSERT_EQ(out.a1_known[static_cast<std::size_t>(out.root)], 1) << "t = " << f.t;
    ASSERT_FALSE(out.no_load) << "t = " << f.t;
    ASSERT_EQ(out.contacts.size(), 2u);
    const double x = out.r1[static_cast<std::size_t>(out.root)].x();
    r1_min = std::min(r1_min, x);
    r1_max = std::max(r1_max, x);
  }
  EXPECT_EQ(kinfuse::testing::allocation_count() - before, 0);
  EXPECT_GE(switches, 15u);  // at every toe-off: 9 right and 8 left in 10 s
  EXPECT_LE(switches, 18u);
  // r1 runs from the contact point to the IMU (eq 28): it spans heel_point to ball_point.
  EXPECT_NEAR(r1_max - r1_min, 0.14 - (-0.03), 1e-9);
  const CandidateContact& c = chain.output().contacts[0];
  EXPECT_TRUE(c.from_imu);
  EXPECT_TRUE(std::isfinite(c.heel_strike_t));
  EXPECT_TRUE(std::isfinite(c.toe_off_t));
}

TEST(ImuContacts, ShippedChainWithInsolesSaysItsContactsComeFromTheInsoles) {
  const Rig s = shipped(true);
  PluginLoader loader(PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR}));
  Chain chain(s.topology, s.layout, loader, "walk.csv");
  EXPECT_TRUE(chain.imu_contact_candidates().empty());
  const std::vector<std::string> notes = chain.fallback_notes();
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("contacts from the insoles of r_foot, l_foot"), std::string::npos)
      << notes[0];
}

TEST(ImuContacts, LoadOnlyPolicyWithoutTheInsoleIsAnErrorNamingIt) {
  Rig s = shipped(false);
  s.topology.switching.policy = "toe_off";
  PluginLoader loader(PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR}));
  try {
    Chain chain(s.topology, s.layout, loader, "bare.csv");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("insole source 'r_insole' is not in bare.csv"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace kinfuse::core
