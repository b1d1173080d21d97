// No heap allocation inside a step: the global operator new/delete of this executable count
// their calls (counting_allocator.cpp), and every filter is stepped over a swinging motion (with
// NaN samples and bad time steps mixed in) between two readings of the counter.
#include <gtest/gtest.h>

#include "filter_factory.hpp"
#include "kinfuse_test/alloc_counter.hpp"
#include "swing_motion.hpp"

namespace kinfuse::filters::testing {

using kinfuse::testing::allocation_count;
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  const long before = allocation_count();
  void* p = ::operator new(64);  // an explicit call cannot be elided, unlike a new-expression
  ::operator delete(p);
  EXPECT_EQ(allocation_count() - before, 1);
}

TEST(NoAllocation, StepAllocatesNothingInAnyFilter) {
  const SwingMotion motion;
  for (const std::string& name : all_filter_names()) {
    for (bool variant : {false, true}) {
      // The variant: complementary's dynamic compensation, model_ekf's gyro bias in motion.
      std::unique_ptr<Filter> f =
          !variant                  ? make_filter(name)
          : name == "complementary" ? make_filter(name, {{"dynamic_compensation", true}})
          : name == "model_ekf"     ? make_filter(name, {{"motion_bias_time", 50.0}})
                                    : make_filter(name);
      f->initialise(startup_still(motion));
      // Inputs prepared beforehand.
      std::vector<FilterInput> inputs(2000);
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        const MotionSample s = motion.at(0.01 * static_cast<double>(k + 1));
        FilterInput& in = inputs[k];
        in.dt = (k % 7 == 3) ? 0.013 : 0.01;
        in.gyr = s.omega;
        in.acc = s.acc;
        in.mag = s.mag;
        in.r1 = motion.r1;
        in.a1_known = (k % 11) != 0;
        if (k % 13 == 0) in.acc.x() = kMissing;
        if (k % 17 == 0) in.gyr.y() = kMissing;
        if (k % 19 == 0) in.mag.z() = kMissing;
        if (k % 101 == 0) in.dt = -1.0;
      }
      const long before = allocation_count();
      double sink = 0.0;
      for (const FilterInput& in : inputs) {
        sink += f->step(in).q.w();
        sink += f->covariance().rows();
      }
      const long after = allocation_count();
      EXPECT_EQ(after - before, 0) << name;
      EXPECT_TRUE(std::isfinite(sink));
    }
  }
}

}  // namespace
}  // namespace kinfuse::filters::testing
