// Bad inputs: NaN measurements are skipped and flagged and never reach the state, bad time steps
// do nothing, gates reject outliers, the specific force handed on (eq 8) is the sample or the
// model, and the free-base case (a1 unknown) is handled.
#include <gtest/gtest.h>

#include <random>

#include "filter_factory.hpp"
#include "swing_motion.hpp"

namespace kinfuse::filters::testing {
namespace {

bool state_finite(const Filter& f) {
  const SegmentEstimate& e = f.estimate();
  return e.q.coeffs().allFinite() && e.omega.allFinite() && e.omega_dot.allFinite() &&
         e.specific_force.allFinite() && Eigen::MatrixXd(f.covariance()).allFinite();
}

TEST(Robustness, NanMeasurementsNeverReachTheStateAndAreFlagged) {
  const SwingMotion motion;
  const double nan = kMissing;
  for (const std::string& name : all_filter_names()) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> pick(0, 9);
    double t = 0.0;
    int flagged_gyr = 0, flagged_acc = 0, flagged_mag = 0;
    for (int k = 0; k < 20000; ++k) {
      t += 0.01;
      FilterInput in = exact_input(motion, t, 0.01);
      const int p = pick(rng);
      if (p == 0) in.gyr.y() = nan;
      if (p == 1) in.acc = Vec3(nan, 0.0, std::numeric_limits<double>::infinity());
      if (p == 2) in.mag.z() = nan;
      if (p == 3) in.a1_earth.x() = nan;  // a broken upstream segment: accelerometer unusable
      const SegmentEstimate& e = f->step(in);
      ASSERT_TRUE(state_finite(*f)) << name << " at step " << k;
      const FilterFlags fl = e.diagnostics.flags;
      if (p == 0) flagged_gyr += fl.has(FilterFlag::kGyrMissing);
      if (p == 1 || p == 3) flagged_acc += fl.has(FilterFlag::kAccMissing);
      if (p == 2 && f->uses_magnetometer()) flagged_mag += fl.has(FilterFlag::kMagMissing);
      if (p > 3) {
        EXPECT_FALSE(
            (fl & (FilterFlag::kGyrMissing | FilterFlag::kAccMissing | FilterFlag::kMagMissing))
                .any())
            << name;
      }
      if (p == 1 || p == 3) {
        // Eq 8 input: the modelled specific force where the sample is missing.
        EXPECT_TRUE(e.specific_force.allFinite());
      } else {
        EXPECT_EQ(e.specific_force, in.acc) << name;
      }
    }
    EXPECT_GT(flagged_gyr, 1500) << name;
    EXPECT_GT(flagged_acc, 3000) << name;
    if (f->uses_magnetometer()) {
      EXPECT_GT(flagged_mag, 1500) << name;
    }
    // Still tracking after all that.
    EXPECT_LT(angle_between(f->estimate().q, motion.at(t).q),
              (name == "gyro_integration" || name == "complementary") ? 10.0 * kDeg : 1.0 * kDeg)
        << name;
  }
}

TEST(Robustness, MissingAccelerometerGivesModelledSpecificForce) {
  const SwingMotion motion;
  for (const char* name : {"model_ekf", "mekf"}) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    double t = 0.0;
    for (int k = 0; k < 3000; ++k) f->step(exact_input(motion, t += 0.01, 0.01));
    FilterInput in = exact_input(motion, t += 0.01, 0.01);
    const Vec3 truth = in.acc;
    in.acc = Vec3::Constant(kMissing);
    const SegmentEstimate& e = f->step(in);
    EXPECT_TRUE(e.diagnostics.flags.has(FilterFlag::kAccMissing));
    EXPECT_LT((e.specific_force - truth).norm(), 0.5) << name;  // eq 2 with the estimate
  }
}

TEST(Robustness, BadTimeStepDoesNothingAndIsFlagged) {
  const SwingMotion motion;
  for (const std::string& name : all_filter_names()) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    double t = 0.0;
    for (int k = 0; k < 100; ++k) f->step(exact_input(motion, t += 0.01, 0.01));
    const Quat before = f->estimate().q;
    for (double dt : {0.0, -0.01, kMissing, std::numeric_limits<double>::infinity()}) {
      const SegmentEstimate& e = f->step(exact_input(motion, t, dt));
      EXPECT_TRUE(e.diagnostics.flags.has(FilterFlag::kBadTimeStep)) << name;
      EXPECT_EQ(e.q.coeffs(), before.coeffs()) << name;
    }
  }
}

// A rejected sample must leave the filter exactly as a missing one does: a twin filter is fed
// the same data with the sample NaN instead.
std::vector<std::pair<std::string, ParamValue>> chain_ready(const std::string& name) {
  if (name == "complementary") return {{"dynamic_compensation", true}};
  return {};
}

TEST(Robustness, AccelerometerImpactIsRejectedByTheGateLikeAMissingSample) {
  const SwingMotion motion;
  for (const char* name : {"model_ekf", "gravity_ekf", "mekf", "complementary"}) {
    auto f = make_filter(name, chain_ready(name));
    auto twin = make_filter(name, chain_ready(name));
    f->initialise(startup_still(motion));
    twin->initialise(startup_still(motion));
    double t = 0.0;
    for (int k = 0; k < 500; ++k) {
      const FilterInput in = exact_input(motion, t += 0.01, 0.01);
      f->step(in);
      twin->step(in);
    }
    FilterInput in = exact_input(motion, t += 0.01, 0.01);
    FilterInput in_missing = in;
    in.acc += Vec3(40.0, 30.0, 0.0);  // a heel-strike-like spike of 50 m/s^2
    in_missing.acc = Vec3::Constant(kMissing);
    const SegmentEstimate& e = f->step(in);
    EXPECT_TRUE(e.diagnostics.flags.has(FilterFlag::kAccRejected)) << name;
    EXPECT_LT(angle_between(e.q, twin->step(in_missing).q), 1e-12) << name;
  }
}

TEST(Robustness, DisturbedMagneticFieldIsRejectedByTheNormGateLikeAMissingSample) {
  const SwingMotion motion;
  for (const char* name : {"model_ekf", "gravity_ekf", "mekf", "complementary"}) {
    auto f = make_filter(name, chain_ready(name));
    auto twin = make_filter(name, chain_ready(name));
    f->initialise(startup_still(motion));
    twin->initialise(startup_still(motion));
    double t = 0.0;
    for (int k = 0; k < 500; ++k) {
      const FilterInput in = exact_input(motion, t += 0.01, 0.01);
      f->step(in);
      twin->step(in);
    }
    for (int k = 0; k < 200; ++k) {
      FilterInput in = exact_input(motion, t += 0.01, 0.01);
      FilterInput in_missing = in;
      in.mag = 1.5 * in.mag + Vec3(0.0, 0.0, 20.0);  // a nearby ferromagnetic object
      in_missing.mag = Vec3::Constant(kMissing);
      const SegmentEstimate& e = f->step(in);
      EXPECT_TRUE(e.diagnostics.flags.has(FilterFlag::kMagRejected)) << name;
      EXPECT_LT(angle_between(e.q, twin->step(in_missing).q), 1e-12) << name;
    }
  }
}

TEST(Robustness, FreeBaseWithUnknownA1StillTracksTheSwing) {
  // The swing's pivot is fixed, so a1 = 0 is right, but the filter is told it does not know a1:
  // it must fall back to a1 = 0 with inflated accelerometer noise and keep tracking.
  const SwingMotion motion;
  for (const char* name : {"model_ekf", "mekf"}) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    double t = 0.0;
    double worst = 0.0;
    for (int k = 0; k < 6000; ++k) {
      FilterInput in = exact_input(motion, t += 0.01, 0.01);
      in.a1_known = false;
      in.a1_earth = Vec3::Constant(kMissing);  // not even finite: must not matter
      const SegmentEstimate& e = f->step(in);
      if (k > 1000) worst = std::max(worst, angle_between(e.q, motion.at(t).q));
      ASSERT_FALSE(e.diagnostics.flags.has(FilterFlag::kAccMissing));
    }
    EXPECT_LT(worst, 1.0 * kDeg) << name;
  }
}

TEST(Robustness, GyroDropoutIsBridged) {
  const SwingMotion motion;
  for (const char* name : {"model_ekf", "mekf"}) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    double t = 0.0;
    for (int k = 0; k < 3000; ++k) {
      FilterInput in = exact_input(motion, t += 0.01, 0.01);
      if (k >= 2000 && k < 2005) in.gyr = Vec3::Constant(kMissing);  // 50 ms dropout
      f->step(in);
    }
    EXPECT_LT(angle_between(f->estimate().q, motion.at(t).q), 0.5 * kDeg) << name;
  }
}

TEST(Robustness, CovarianceHasTheDocumentedShape) {
  const std::pair<const char*, int> shapes[] = {{"model_ekf", 18},
                                                {"gravity_ekf", 18},
                                                {"mekf", 6},
                                                {"gyro_integration", 3},
                                                {"complementary", 0}};
  const SwingMotion motion;
  for (const auto& [name, n] : shapes) {
    auto f = make_filter(name);
    f->initialise(startup_still(motion));
    EXPECT_EQ(f->covariance().rows(), n) << name;
    EXPECT_EQ(f->covariance().cols(), n) << name;
    const SegmentEstimate& e = f->step(exact_input(motion, 0.01, 0.01));
    if (n > 0) {
      EXPECT_NEAR(e.diagnostics.covariance_trace, f->covariance().trace(),
                  1e-12 * f->covariance().trace());
    }
  }
}

}  // namespace
}  // namespace kinfuse::filters::testing
