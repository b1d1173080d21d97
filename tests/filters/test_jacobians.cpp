// The hand-written Jacobians (eqs 25-26 of model_ekf, the error-state ones of mekf, the
// consistency projection) against central finite differences at random states.
#include <gtest/gtest.h>

#include <random>

#include "kinfuse/params.hpp"
#include "kinfuse_filters/mekf.hpp"
#include "kinfuse_filters/quat_rate_ekf.hpp"

namespace kinfuse::filters {
namespace {

using Ekf = QuatRateEkf;

// Central finite-difference Jacobian of fn: R^N -> R^M at x.
template <int M, int N, class Fn>
Eigen::Matrix<double, M, N> numeric_jacobian(Fn fn, const Eigen::Matrix<double, N, 1>& x,
                                             double h = 1e-6) {
  Eigen::Matrix<double, M, N> J;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    J.col(j) = (fn(xp) - fn(xm)) / (2.0 * h);
  }
  return J;
}

// Largest |a - b| relative to max(1, |b|), elementwise.
template <class A, class B>
double max_rel_diff(const A& a, const B& b) {
  return ((a - b).array().abs() / b.array().abs().max(1.0)).maxCoeff();
}

Ekf::State random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Ekf::State x;
  for (int i = 0; i < Ekf::kStates; ++i) x[i] = u(rng);
  x.segment<3>(Ekf::kOmega) *= 4.0;      // rad/s
  x.segment<3>(Ekf::kOmegaDot) *= 30.0;  // rad/s^2
  x.segment<4>(Ekf::kQuat) *= 1.2;       // not unit on purpose
  return x;
}

Ekf::MeasurementContext random_context(std::mt19937& rng, AccelerometerModel model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Ekf::MeasurementContext c;
  c.model = model;
  c.a1_earth = 5.0 * Vec3(u(rng), u(rng), u(rng));
  c.r1 = 0.4 * Vec3(u(rng), u(rng), u(rng));
  c.field_dir_earth = Vec3(u(rng), u(rng), u(rng)).normalized();
  return c;
}

TEST(ModelEkfJacobians, ProcessJacobianEq25MatchesFiniteDifferences) {
  std::mt19937 rng(7);
  for (bool taylor2 : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Ekf::State x = random_state(rng);
      const double dt = 0.004 + 0.001 * trial;
      const auto fd = numeric_jacobian<18, 18>(
          [&](const Ekf::State& s) { return Ekf::process(s, dt, taylor2); }, x);
      const Ekf::StateCov A = Ekf::process_jacobian(x, dt, taylor2);
      EXPECT_LT(max_rel_diff(A, fd), 1e-8) << "trial " << trial;
    }
  }
}

TEST(ModelEkfJacobians, ProcessJacobianHasTheBlockSparsityOfEq17) {
  std::mt19937 rng(8);
  const Ekf::State x = random_state(rng);
  const Ekf::StateCov A = Ekf::process_jacobian(x, 0.01);
  EXPECT_EQ((A.array() != 0.0).count(), 89);              // of 324 (R([0, w]) has a zero diagonal)
  EXPECT_TRUE(A.middleCols<4>(Ekf::kQuatDdot).isZero());  // eq 17: nothing depends on q_ddot
  EXPECT_EQ((Ekf::process_jacobian(x, 0.01, true).array() != 0.0).count(), 93);
}

TEST(ModelEkfJacobians, MeasurementJacobianEq26MatchesFiniteDifferencesBothModels) {
  std::mt19937 rng(9);
  for (AccelerometerModel model :
       {AccelerometerModel::kKinematic, AccelerometerModel::kGravityOnly}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Ekf::State x = random_state(rng);
      const Ekf::MeasurementContext c = random_context(rng, model);
      const auto fd =
          numeric_jacobian<12, 18>([&](const Ekf::State& s) { return Ekf::measurement(s, c); }, x);
      const Ekf::MeasJacobian H = Ekf::measurement_jacobian(x, c);
      EXPECT_LT(max_rel_diff(H, fd), 1e-6) << "trial " << trial;
      EXPECT_LE((H.array() != 0.0).count(), 48);  // of 216
    }
  }
}

TEST(ModelEkfJacobians, MeasurementModelIsInvariantToQuaternionScale) {
  std::mt19937 rng(10);
  const Ekf::State x = random_state(rng);
  Ekf::State x2 = x;
  x2.segment<4>(Ekf::kQuat) *= 1.7;
  const Ekf::MeasurementContext c = random_context(rng, AccelerometerModel::kKinematic);
  EXPECT_LT((Ekf::measurement(x, c) - Ekf::measurement(x2, c)).norm(), 1e-12);
}

TEST(ModelEkfJacobians, ConsistencyProjectionJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Ekf::State x = random_state(rng);
    Ekf::ProjectionJacobian G;
    const Ekf::State y = Ekf::project(x, &G);
    using Core = Eigen::Matrix<double, Ekf::kCore, 1>;
    const auto fd = numeric_jacobian<18, Ekf::kCore>(
        [&](const Core& c) {
          Ekf::State s = x;
          s.head<Ekf::kCore>() = c;
          return Ekf::project(s, nullptr);
        },
        Core(x.head<Ekf::kCore>()));
    EXPECT_LT(max_rel_diff(G, fd), 1e-6) << "trial " << trial;
    EXPECT_NEAR(y.segment<4>(Ekf::kQuat).norm(), 1.0, 1e-15);
    // q_dot and q_ddot are the derivatives of q along w, w_dot (eq 17's definitions).
    const Quat q = to_quat(y.segment<4>(Ekf::kQuat));
    const Vec3 w = y.segment<3>(Ekf::kOmega);
    const Quat qd = q * Quat(0.0, w.x(), w.y(), w.z());
    EXPECT_LT((y.segment<4>(Ekf::kQuatDot) - 0.5 * to_vec4(qd)).norm(), 1e-14);
  }
}

TEST(ModelEkfJacobians, CorePredictEqualsBlockOfDenseEq21) {
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, 18, 18> L;
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) L(i, j) = n(rng);
  const Ekf::StateCov P = L * L.transpose();
  Ekf::State qd;
  for (int i = 0; i < 18; ++i) qd[i] = std::abs(n(rng));
  const Ekf::State x = random_state(rng);
  const double dt = 0.011;
  for (bool taylor2 : {false, true}) {
    const Ekf::StateCov A = Ekf::process_jacobian(x, dt, taylor2);
    const Ekf::StateCov dense = A * P * A.transpose() + Ekf::StateCov(qd.asDiagonal());
    const Ekf::CoreCov core = Ekf::predict_core_covariance(P, dt, qd, taylor2);
    EXPECT_LT(max_rel_diff(core, dense.topLeftCorner<10, 10>()), 1e-12);
  }
}

// --- mekf -----------------------------------------------------------------------------------

using Vec6 = Eigen::Matrix<double, 6, 1>;

TEST(MekfJacobians, ErrorTransitionMatchesFiniteDifferences) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Vec3 gyr = 6.0 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 bias = 0.1 * Vec3(u(rng), u(rng), u(rng));
    const double dt = 0.02;
    const Quat q_next = q * quat_exp((gyr - bias) * dt);
    // Error after one step as a function of the error before it (nominal propagated alike).
    auto next_error = [&](const Vec6& e) {
      const Quat qp = q * quat_exp(e.head<3>());
      const Vec3 bp = bias + e.tail<3>();
      const Quat qp_next = qp * quat_exp((gyr - bp) * dt);
      Vec6 out;
      out.head<3>() = quat_log(q_next.conjugate() * qp_next);
      out.tail<3>() = e.tail<3>();
      return out;
    };
    const auto fd = numeric_jacobian<6, 6>(next_error, Vec6::Zero());
    EXPECT_LT(max_rel_diff(Mekf::error_transition(gyr - bias, dt), fd), 1e-7) << trial;
  }
}

TEST(MekfJacobians, AccelerometerJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Vec3 w = 5.0 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 wd = 30.0 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 a1 = 5.0 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 r1 = 0.4 * Vec3(u(rng), u(rng), u(rng));
    auto h = [&](const Vec6& e) {
      return Mekf::accelerometer_model(q * quat_exp(e.head<3>()), w - e.tail<3>(), wd, a1, r1);
    };
    const auto fd = numeric_jacobian<3, 6>(h, Vec6::Zero());
    EXPECT_LT(max_rel_diff(Mekf::accelerometer_jacobian(q, w, a1, r1), fd), 1e-7) << trial;
  }
}

TEST(MekfJacobians, HeadingJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Vec3 b_earth = Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec3 m_seg = Vec3(u(rng), u(rng), u(rng)).normalized();
    double psi = 0.0;
    Mekf::HeadingJacobian J;
    if (!Mekf::heading_error(q, m_seg, b_earth, &psi, &J)) continue;
    ++checked;
    auto h = [&](const Vec6& e) {
      double p = 0.0;
      Mekf::heading_error(q * quat_exp(e.head<3>()), m_seg, b_earth, &p, nullptr);
      return Eigen::Matrix<double, 1, 1>(p);
    };
    const auto fd = numeric_jacobian<1, 6>(h, Vec6::Zero());
    EXPECT_LT(max_rel_diff(J, fd), 1e-6) << trial;
  }
  EXPECT_GT(checked, 20);
}

TEST(MekfJacobians, HeadingErrorIsTheRotationAboutEarthVertical) {
  const Quat truth = Quat(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
  const Vec3 b_earth = Vec3(std::cos(1.1), -std::sin(1.1), 0.0);
  const Vec3 m_seg = rotate_inverse(truth, b_earth);
  const double eps = 0.2;
  // Estimate rotated by +eps about Earth Y: the innovation must say -eps.
  const Quat est = Quat(Eigen::AngleAxisd(eps, Vec3::UnitY())) * truth;
  double psi = 0.0;
  ASSERT_TRUE(Mekf::heading_error(est, m_seg, b_earth, &psi, nullptr));
  EXPECT_NEAR(psi, -eps, 1e-12);
  // The right orientation gives zero heading error, here for a horizontal field.
  const Vec3 b_flat = Vec3::UnitX();
  const Vec3 m_flat = rotate_inverse(truth, b_flat);
  ASSERT_TRUE(Mekf::heading_error(truth, m_flat, b_flat, &psi, nullptr));
  EXPECT_NEAR(psi, 0.0, 1e-12);
}

TEST(RateDifferentiatorTest, ExactForQuadraticRatesWithUnequalSteps) {
  RateDifferentiator d;
  auto w = [](double t) { return Vec3(1.0 + 2.0 * t - 3.0 * t * t, -t * t, 0.5 * t); };
  auto wdot = [](double t) { return Vec3(2.0 - 6.0 * t, -2.0 * t, 0.5); };
  const double steps[] = {0.01, 0.013, 0.007, 0.011, 0.009};
  double t = 0.0;
  Vec3 out;
  EXPECT_FALSE(d.update(w(t), 0.01, &out));
  int k = 0;
  for (double h : steps) {
    t += h;
    ASSERT_TRUE(d.update(w(t), h, &out));
    if (k++ >= 1) {
      EXPECT_LT((out - wdot(t)).norm(), 1e-9) << "t " << t;
    }
  }
  // Noise gain of the uniform 3-point formula: (1.5^2 + 2^2 + 0.5^2) / dt^2.
  RateDifferentiator u;
  for (int i = 0; i < 3; ++i) u.update(Vec3::Zero(), 0.01, &out);
  EXPECT_NEAR(u.noise_gain2(), 6.5e4, 1e-6);
}

}  // namespace
}  // namespace kinfuse::filters
