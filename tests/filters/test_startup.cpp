// Start-up (eqs 12-13) of every filter: the initial orientation maps the still accelerometer
// mean onto Earth +Y and the still field into the Earth X-Y plane; StillPeriod::q0 is honoured;
// unusable still periods and out-of-order calls are reported.
#include <gtest/gtest.h>

#include <random>

#include "filter_factory.hpp"
#include "kinfuse/errors.hpp"
#include "swing_motion.hpp"

namespace kinfuse::filters::testing {
namespace {

StillPeriod random_still(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
  StillPeriod s;
  s.acc = -rotate_inverse(q, gravity_earth()) + 0.01 * Vec3(u(rng), u(rng), u(rng));
  s.mag = rotate_inverse(q, Vec3(20.0, -40.0, 5.0)) + 0.1 * Vec3(u(rng), u(rng), u(rng));
  s.gyr = 0.01 * Vec3(u(rng), u(rng), u(rng));
  s.duration = 1.0;
  return s;
}

TEST(Startup, OrientationMapsStillAccelerationOntoUpAndFieldIntoXYPlane) {
  std::mt19937 rng(21);
  for (const std::string& name : all_filter_names()) {
    for (int trial = 0; trial < 10; ++trial) {
      const StillPeriod s = random_still(rng);
      auto f = make_filter(name);
      f->initialise(s);
      const Quat q = f->estimate().q;
      const Vec3 up = rotate(q, s.acc).normalized();  // eq 13: Earth Y along a(0)
      EXPECT_LT((up - Vec3::UnitY()).norm(), 1e-12) << name;
      const Vec3 field = rotate(q, s.mag);  // eq 12: B_E
      EXPECT_NEAR(field.z(), 0.0, 1e-9) << name;
      EXPECT_GT(field.x(), 0.0) << name;  // X towards magnetic north
      EXPECT_NEAR(std::abs(q.norm() - 1.0), 0.0, 1e-14);
      if (f->uses_magnetometer()) {
        EXPECT_LT((f->earth_field() - field).norm(), 1e-9) << name;
      }
    }
  }
}

TEST(Startup, GivenInitialOrientationIsUsedAndFixesEarthField) {
  std::mt19937 rng(22);
  const StillPeriod base = random_still(rng);
  const Quat q0 = Quat(Eigen::AngleAxisd(0.7, Vec3(0.2, 1.0, -0.3).normalized()));
  for (const std::string& name : all_filter_names()) {
    StillPeriod s = base;
    s.q0 = q0;
    auto f = make_filter(name);
    f->initialise(s);
    EXPECT_LT(angle_between(f->estimate().q, q0), 1e-12) << name;
    if (f->uses_magnetometer()) {
      EXPECT_LT((f->earth_field() - rotate(q0, s.mag)).norm(), 1e-9) << name;  // eq 12
    }
  }
}

TEST(Startup, WithoutMagnetometerHeadingFollowsSegmentXAxis) {
  std::mt19937 rng(23);
  const StillPeriod s = random_still(rng);
  auto f = make_filter("model_ekf", {{"use_magnetometer", false}});
  f->initialise(s);
  EXPECT_FALSE(f->uses_magnetometer());
  EXPECT_LT((rotate(f->estimate().q, s.acc).normalized() - Vec3::UnitY()).norm(), 1e-12);
  const Vec3 x_earth = rotate(f->estimate().q, Vec3::UnitX());
  EXPECT_NEAR(x_earth.z(), 0.0, 1e-12);  // segment X projects onto Earth X
  EXPECT_TRUE(f->earth_field().hasNaN());
}

TEST(Startup, MissingAccelerometerMeanIsADataError) {
  for (const std::string& name : all_filter_names()) {
    auto f = make_filter(name);
    StillPeriod s;  // acc NaN
    EXPECT_THROW(f->initialise(s), DataError) << name;
  }
}

TEST(Startup, StepBeforeInitialiseIsAUsageError) {
  for (const std::string& name : all_filter_names()) {
    auto f = make_filter(name);
    FilterInput in;
    EXPECT_THROW(f->step(in), UsageError) << name;
  }
}

TEST(Startup, StillPeriodGyroMeanIsSubtractedAsBias) {
  // A still segment whose gyro reads the still-period mean: nothing may rotate.
  StillMotion still;
  still.q = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()));
  StillPeriod s = startup_still(still);
  s.gyr = Vec3(0.01, -0.02, 0.015);
  for (const std::string& name : all_filter_names()) {
    auto f = make_filter(name);
    f->initialise(s);
    FilterInput in;
    in.dt = 0.01;
    in.gyr = s.gyr;
    in.acc = s.acc;
    in.mag = s.mag;
    for (int i = 0; i < 1000; ++i) f->step(in);
    EXPECT_LT(angle_between(f->estimate().q, still.q), 1e-6) << name;
  }
}

}  // namespace
}  // namespace kinfuse::filters::testing
