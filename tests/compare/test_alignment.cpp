// Removal of the one constant rotation between the reference world and the Earth frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse_core/eval/alignment.hpp"
#include "kinfuse_core/eval/metrics.hpp"

namespace kinfuse::core::eval {
namespace {

// A tumbling reference trajectory (segment -> W).
std::vector<Quat> tumbling(std::size_t n, std::vector<double>* t) {
  std::vector<Quat> q;
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = 0.01 * static_cast<double>(i);
    t->push_back(ti);
    q.emplace_back(Eigen::AngleAxisd(1.3 * std::sin(0.7 * ti), Vec3::UnitZ()) *
                   Eigen::AngleAxisd(0.8 * std::cos(1.1 * ti), Vec3::UnitX()) *
                   Eigen::AngleAxisd(2.0 * ti, Vec3(1, 1, 0).normalized()));
  }
  return q;
}

TEST(EvalAlignment, EstimateRotatedByKnownConstantRotationScoresZeroError) {
  std::vector<double> t;
  const auto q_ref = tumbling(3000, &t);
  // E -> W: the shared recordings are z up, our Earth frame is Y up, plus a heading offset.
  const Quat q_we =
      Quat(Eigen::AngleAxisd(0.9, Vec3::UnitZ()) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
  std::vector<Quat> q_est;
  for (std::size_t i = 0; i < q_ref.size(); ++i) {
    Quat e = q_we.conjugate() * q_ref[i];
    if (i % 2) e.coeffs() = -e.coeffs();  // the sign of a quaternion must not matter
    q_est.push_back(e);
  }
  const WorldAlignment a = estimate_world_alignment(q_ref, q_est, t);
  EXPECT_EQ(a.samples, q_ref.size());
  EXPECT_LT(angle_between(a.q_we, q_we), 1e-9);
  EXPECT_GE(a.q_we.w(), 0.0);
  const auto err = orientation_errors_deg(q_ref, q_est, a.q_we);
  for (double e : err) ASSERT_LT(e, 1e-6);
}

TEST(EvalAlignment, ConstantResidualRotationIsReportedAsItsAngle) {
  // An estimate off by a body-side rotation of 3 degrees (not removable by a world rotation
  // when the body tumbles) gives about 3 degrees.
  std::vector<double> t;
  const auto q_ref = tumbling(3000, &t);
  const Quat q_we(Eigen::AngleAxisd(-0.4, Vec3::UnitY()));
  const Quat body(Eigen::AngleAxisd(3.0 * M_PI / 180.0, Vec3::UnitX()));
  std::vector<Quat> q_est;
  for (const auto& q : q_ref) q_est.push_back(q_we.conjugate() * q * body);
  const WorldAlignment a = estimate_world_alignment(q_ref, q_est, t);
  const auto err = orientation_errors_deg(q_ref, q_est, a.q_we);
  const BoxStats b = box_stats(err);
  EXPECT_NEAR(b.median, 3.0, 0.6);
  EXPECT_LT(b.whisker_hi, 6.0);
}

TEST(EvalAlignment, NoisyEstimateRecoversRotationAndSkipsMissingReference) {
  std::vector<double> t;
  auto q_ref = tumbling(5000, &t);
  const Quat q_we(Eigen::AngleAxisd(2.5, Vec3(0.3, -1.0, 0.2).normalized()));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);  // ~1 degree per axis
  std::vector<Quat> q_est;
  for (const auto& q : q_ref) {
    const Vec3 dv(noise(rng), noise(rng), noise(rng));
    q_est.push_back(q_we.conjugate() * q * Quat(Eigen::AngleAxisd(dv.norm(), dv.normalized())));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < q_ref.size(); i += 10) q_ref[i] = Quat(nan, nan, nan, nan);
  // A wild estimate during the first second (settling) is excluded by skip_seconds.
  for (std::size_t i = 0; i < 100; ++i) q_est[i] = Quat::Identity();
  const WorldAlignment a = estimate_world_alignment(q_ref, q_est, t, 1.0);
  EXPECT_EQ(a.samples, 4900u - 490u);
  EXPECT_LT(angle_between(a.q_we, q_we) * 180.0 / M_PI, 0.1);
  const auto err = orientation_errors_deg(q_ref, q_est, a.q_we);
  EXPECT_TRUE(std::isnan(err[10]));
  std::vector<double> tail(err.begin() + 100, err.end());
  // Rotation angle = |dv|, Maxwell distributed: median 1.538 sigma = 0.0154 rad = 0.88 deg.
  EXPECT_NEAR(box_stats(tail).median, 0.88, 0.08);
}

TEST(EvalAlignment, NoUsableSampleIsADataError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Quat> q_ref{Quat(nan, nan, nan, nan)};
  const std::vector<Quat> q_est{Quat::Identity()};
  const std::vector<double> t{0.0};
  EXPECT_THROW(estimate_world_alignment(q_ref, q_est, t), DataError);
}

}  // namespace
}  // namespace kinfuse::core::eval
