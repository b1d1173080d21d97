// The fast forms of the filter steps against their plain formulation: the closed-form predict
// and covariance trace of model_ekf / gravity_ekf against the products with the projection
// Jacobian G, on random states and covariances and along whole runs.
#include <gtest/gtest.h>

#include <random>

#include "filter_factory.hpp"
#include "swing_motion.hpp"

namespace kinfuse::filters::testing {
namespace {

using Ekf = QuatRateEkf;
using Overrides = std::vector<std::pair<std::string, ParamValue>>;

Ekf::CoreCov random_covariance(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Ekf::CoreCov L;
  for (int i = 0; i < Ekf::kCore; ++i)
    for (int j = 0; j < Ekf::kCore; ++j) L(i, j) = n(rng);
  return L * L.transpose();
}

TEST(ModelEkfPredict, ClosedFormPredictEqualsThePredictThroughTheProjectionJacobian) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Ekf::CoreCov C = random_covariance(rng);
    Ekf::State x = Ekf::State::Zero();
    for (int i = 0; i < Ekf::kCore; ++i) x[i] = (trial % 2 == 0 ? 1.0 : 5.0) * n(rng);
    const double q_norm = x.segment<4>(Ekf::kQuat).norm();
    Ekf::ProjectionJacobian G;
    const Ekf::State y = Ekf::project(x, &G);
    Ekf::State qd;
    for (int i = 0; i < Ekf::kStates; ++i) qd[i] = std::abs(n(rng));
    for (const double dt : {0.001, 0.01, 0.05}) {
      for (const bool taylor2 : {false, true}) {
        const Ekf::CoreCov a = Ekf::predict_core_from_core(C, G, dt, qd, taylor2);
        const Ekf::CoreCov b = Ekf::predict_core_projected(C, y, q_norm, dt, qd, taylor2);
        EXPECT_LT((a - b).norm(), 1e-12 * a.norm()) << "trial " << trial << " dt " << dt;
      }
    }
  }
}

TEST(ModelEkfCovariance, DiagnosticTraceEqualsTheTraceOfTheFullCovarianceOnEveryStep) {
  // covariance_trace is computed in closed form from the core block; covariance() forms the
  // 18x18 G C G^T. Both on a noisy swing with missing samples, for each variant.
  const std::vector<std::pair<std::string, Overrides>> variants = {
      {"model_ekf", {}},
      {"model_ekf", {{"mag_update", std::string("heading")}}},
      {"model_ekf", {{"use_magnetometer", false}}},
      {"model_ekf", {{"quat_integration", std::string("euler")}}},
      {"gravity_ekf", {}}};
  const SwingMotion motion;
  for (const auto& [name, overrides] : variants) {
    auto f = make_filter(name, overrides);
    f->initialise(startup_still(motion));
    std::mt19937 rng(3);
    std::normal_distribution<double> n01(0.0, 1.0);
    double worst = 0.0;
    for (int k = 1; k <= 1500; ++k) {
      FilterInput in = exact_input(motion, 0.01 * k, 0.01);
      in.gyr += Vec3(n01(rng), n01(rng), n01(rng)) * (0.3 * kDeg);
      in.acc += Vec3(n01(rng), n01(rng), n01(rng)) * 0.03;
      if (k % 37 == 0) in.mag.setConstant(kMissing);
      if (k % 53 == 0) in.acc.setConstant(kMissing);
      const SegmentEstimate& e = f->step(in);
      const double full = f->covariance().trace();
      worst = std::max(worst, std::abs(e.diagnostics.covariance_trace - full) / full);
    }
    EXPECT_LT(worst, 1e-12) << name << " " << overrides.size();
  }
}

TEST(MeasurementGates, NormComparisonsWithoutSquareRootsEqualTheNormTests) {
  // norm_below / norm_above skip the square root away from the threshold: the same decisions as
  // v.norm() < t and v.norm() > t, also for vectors within a few ulps of the threshold.
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> ulps(-4, 4);
  int near = 0;
  for (int i = 0; i < 200000; ++i) {
    const double t = std::abs(n(rng)) * std::pow(10.0, n(rng));
    Vec3 v = Vec3(n(rng), n(rng), n(rng));
    v *= (i % 2 == 0 ? t / v.norm() : std::abs(n(rng)) * t / v.norm());
    for (int k = ulps(rng); k != 0; k += k > 0 ? -1 : 1) v.x() = std::nextafter(v.x(), k * 1e300);
    near += std::abs(v.norm() - t) < 1e-15 * t;
    ASSERT_EQ(norm_below(v, t), v.norm() < t) << i;
    ASSERT_EQ(norm_above(v, t), v.norm() > t) << i;
  }
  EXPECT_GT(near, 10000);  // the boundary cases were exercised
  EXPECT_FALSE(norm_below(Vec3(0.0, 0.0, 0.0), 0.0));
  EXPECT_FALSE(norm_below(Vec3(1.0, 0.0, 0.0), -1.0));
  EXPECT_FALSE(norm_above(Vec3(kMissing, 0.0, 0.0), 1.0));
}

TEST(MeasurementGates, AsinToRoundingEqualsTheLibraryAsinWithinTwoUlps) {
  // The dip's arcsine: within 2 ulps of std::asin on uniform and clustered arguments (both
  // sides of the 1/2 switch, near +-1, tiny), odd, exact at 0 and +-1, NaN for NaN.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> lg(-300.0, 0.0);
  double worst_ulps = 0.0;
  auto check = [&](double x) {
    const double ref = std::asin(x);
    const double ulp = std::nextafter(std::abs(ref), 10.0) - std::abs(ref);
    worst_ulps = std::max(worst_ulps, std::abs(asin_to_rounding(x) - ref) / ulp);
  };
  for (int i = 0; i < 400000; ++i) {
    check(u(rng));
    check(std::pow(10.0, lg(rng)) * (i % 2 == 0 ? 1.0 : -1.0));  // tiny
    check(1.0 - std::pow(10.0, lg(rng) / 20.0));                 // near 1
    check(0.5 + 1e-6 * u(rng));                                  // at the switch
  }
  EXPECT_LE(worst_ulps, 2.0);
  EXPECT_EQ(asin_to_rounding(0.0), 0.0);
  EXPECT_EQ(asin_to_rounding(1.0), std::asin(1.0));
  EXPECT_EQ(asin_to_rounding(-1.0), -std::asin(1.0));
  EXPECT_EQ(asin_to_rounding(-0.3), -asin_to_rounding(0.3));
  EXPECT_TRUE(std::isnan(asin_to_rounding(kMissing)));
}

TEST(MekfStepRotation, SeriesBelowPointTwoRadiansEqualsTheSineCosineForms) {
  // step_rotation() uses series below 0.2 rad: exp(phi), R(phi)^T and Jr(phi) against
  // quat_exp's closed form (sin/cos), its rotation matrix and right_jacobian_so3() on random
  // axes and angles from 1e-9 to 0.2 rad, and continuity across the switch.
  std::mt19937 rng(19);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> lg(-9.0, std::log10(0.2));
  double worst_q = 0.0, worst_rt = 0.0, worst_jr = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 phi = std::pow(10.0, lg(rng)) * Vec3(n(rng), n(rng), n(rng)).normalized();
    const double a = phi.norm();
    Mat3 Rt, Jr;
    const Quat dq = Mekf::step_rotation(phi, &Rt, &Jr);
    const double s = std::sin(0.5 * a) / a;
    const Quat ref(std::cos(0.5 * a), s * phi.x(), s * phi.y(), s * phi.z());
    worst_q = std::max(worst_q, (dq.coeffs() - ref.coeffs()).cwiseAbs().maxCoeff());
    worst_rt = std::max(worst_rt, (Rt - ref.toRotationMatrix().transpose()).norm());
    const Mat3 k = skew(phi);
    // Jr in closed form; below 1e-4 rad its own cancellation (1e-16 / a^2) exceeds the series'.
    const Mat3 jr_ref =
        a < 1e-4 ? Mat3(Mat3::Identity() - 0.5 * k + k * k / 6.0) : right_jacobian_so3(phi);
    worst_jr = std::max(worst_jr, (Jr - jr_ref).norm());
  }
  EXPECT_LT(worst_q, 4e-16);
  EXPECT_LT(worst_rt, 2e-15);
  EXPECT_LT(worst_jr, 1e-12);
  Mat3 Rt_a, Jr_a, Rt_b, Jr_b;
  Mekf::step_rotation(Vec3(0.2 * (1.0 - 1e-15), 0.0, 0.0), &Rt_a, &Jr_a);
  Mekf::step_rotation(Vec3(0.2, 0.0, 0.0), &Rt_b, &Jr_b);
  EXPECT_LT((Jr_a - Jr_b).norm(), 1e-14);
  EXPECT_LT((Rt_a - Rt_b).norm(), 1e-14);
}

TEST(QuatExp, SeriesForSmallAnglesEqualsSineAndCosineToRounding) {
  // quat_exp uses Taylor series below 0.2 rad: compare with the closed form on random axes and
  // angles from 1e-8 to 0.2 rad, and check the unit norm.
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> lg(-8.0, std::log10(0.2));
  double worst = 0.0, worst_norm = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
    const double a = std::pow(10.0, lg(rng));
    const Vec3 theta = a * axis;
    const Quat q = quat_exp(theta);
    const double s = std::sin(0.5 * a) / a;
    const Quat ref(std::cos(0.5 * a), s * theta.x(), s * theta.y(), s * theta.z());
    worst = std::max(worst, (q.coeffs() - ref.coeffs()).cwiseAbs().maxCoeff());
    worst_norm = std::max(worst_norm, std::abs(q.norm() - 1.0));
  }
  EXPECT_LT(worst, 4e-16);
  EXPECT_LT(worst_norm, 4e-16);
  // Either side of the switch to sin/cos the result is continuous to rounding.
  const Quat below = quat_exp(Vec3(0.2 * (1.0 - 1e-15), 0.0, 0.0));
  const Quat above = quat_exp(Vec3(0.2, 0.0, 0.0));
  EXPECT_LT((below.coeffs() - above.coeffs()).norm(), 1e-15);
}

TEST(ComplementaryHeading, ClosedFormHeadingTermEqualsThePlainHorizontalProjections) {
  // heading_term() (the sine of the heading difference along v̂_a, |hm_est| fixed per run)
  // against heading_term_plain() (the projections normalised and crossed): the same decision
  // and the same term to rounding on random attitudes, fields and field directions, also for
  // fields whose horizontal part lies within a few ulps of the 0.1 limit.
  std::mt19937 rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> ulps(-4, 4);
  int rejected = 0, near = 0;
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const Quat q = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Mat3 Rt = q.toRotationMatrix().transpose();
    const Vec3 up = Rt.col(1);
    Vec3 dir = Vec3(n(rng), n(rng), n(rng)).normalized();
    if (i % 5 == 1) dir = Vec3(0.1, std::sqrt(0.99), 0.0);  // |hm_est| at the limit
    Vec3 mag = 50.0 * std::abs(n(rng)) * Vec3(n(rng), n(rng), n(rng)).normalized();
    if (i % 3 == 0) {  // |hm| = 0.1 |m| (within rounding) or a vertical field
      const Vec3 side = up.cross(Vec3(n(rng), n(rng), n(rng))).normalized();
      const double h = i % 9 == 0 ? 0.0 : 0.1;
      mag = 40.0 * (std::sqrt(1.0 - h * h) * up * (i % 2 == 0 ? 1.0 : -1.0) + h * side);
      for (int k = ulps(rng); k != 0; k += k > 0 ? -1 : 1)
        mag.x() = std::nextafter(mag.x(), k * 1e300);
    }
    const double norm = mag.norm();
    const double share = MagDisturbanceDetector::up_share(mag, norm, up);
    near += std::abs((mag / norm - share * up).norm() - 0.1) < 1e-14;
    const double weight = 0.5 + std::abs(n(rng));
    Vec3 a = Vec3::Zero(), b = Vec3::Zero();
    const bool ok_a = Complementary::heading_term(Complementary::heading_reference(dir), Rt, mag,
                                                  norm, mag.dot(up), weight, &a);
    const bool ok_b = Complementary::heading_term_plain(Rt, mag, norm, dir, weight, &b);
    ASSERT_EQ(ok_a, ok_b) << i;
    rejected += !ok_a;
    if (ok_a) worst = std::max(worst, (a - b).norm() / weight);
  }
  EXPECT_LT(worst, 1e-13);
  EXPECT_GT(rejected, 10000);  // both limits were exercised
  EXPECT_GT(near, 1000);
}

}  // namespace
}  // namespace kinfuse::filters::testing
