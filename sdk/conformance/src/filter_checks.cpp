// Conformance checks of the Filter kind (filter.hpp): start-up (eqs 12-13), unit quaternion,
// time steps, missing measurements, determinism (also across instances and threads), no
// allocation in step(); the optional capabilities (correction, heading shift, smoothing).
#include <Eigen/Eigenvalues>
#include <barrier>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "common.hpp"
#include "kinfuse/heading_shift.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/orientation_correction.hpp"
#include "kinfuse/smoothing.hpp"
#include "motion.hpp"

namespace kinfuse::conformance {
namespace {

using internal::catch_all;
using internal::Caught;
using internal::describe;
using internal::make_motion;
using internal::MotionOptions;
using internal::still_at;
using internal::tilt_error;

constexpr double kDeg = M_PI / 180.0;
// Gyroscope only and noiseless, the backward pass of a Smoothable filter retraces the forward one
// to this, rad (smoothing.hpp).
constexpr double kReversedGyroOnlyTolerance = 0.01;

std::shared_ptr<Filter> make(const Subject<Filter>& s) {
  return s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
}

/// Runs `f` over the motion from its still start; returns false (after a failure) on the first
/// non-finite estimate.
bool run_motion(Filter& f, const internal::Motion& m) {
  f.initialise(still_at(m.q0));
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    const SegmentEstimate& e = f.step(m.inputs[i]);
    if (!internal::finite(e.q)) {
      ADD_FAILURE() << "the quaternion became non-finite at step " << i;
      return false;
    }
  }
  return true;
}

void check_startup(const Subject<Filter>& s) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    const Quat q_true = internal::random_orientation(rng);
    const StillPeriod still = still_at(q_true);
    auto f = make(s);
    f->initialise(still);
    const Quat q = f->estimate().q.normalized();
    const Vec3 up = rotate(q, still.acc.normalized());
    EXPECT_LT((up - Vec3::UnitY()).norm(), 0.01)
        << "after start-up q maps the still accelerometer mean to [" << up.transpose()
        << "], not to +Y (eq 13)";
    if (f->uses_magnetometer()) {
      const Vec3 b = rotate(q, still.mag);
      EXPECT_LT(std::abs(b.z()), 0.01 * b.norm())
          << "after start-up the field q S_B(0) has a Z component " << b.z()
          << " (it must lie in the Earth X-Y plane, eq 13)";
      EXPECT_GT(b.x(), 0.0) << "after start-up the field points to -X";
      const Vec3 be = f->earth_field();
      EXPECT_LT((be - b).norm(), 0.01 * b.norm())
          << "earth_field() [" << be.transpose() << "] is not q(0) S_B(0) q(0)* (eq 12)";
      EXPECT_LT(angle_between(q, q_true), 0.01)
          << "with gravity and field the start-up orientation is fully determined";
    }
    if (::testing::Test::HasFailure()) return;
  }
  // An imposed start-up orientation (StillPeriod::q0) is taken as it is.
  const Quat q_true = internal::random_orientation(rng);
  StillPeriod still = still_at(q_true);
  still.q0 = q_true;
  auto f = make(s);
  f->initialise(still);
  EXPECT_LT(angle_between(f->estimate().q.normalized(), q_true), 0.01)
      << "initialise() with StillPeriod::q0 set does not start at q0";
}

void check_unit(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 20000;
  o.rate_amplitude = 3.0;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.05;
  o.mag_noise = 0.5;
  o.seed = 11;
  const internal::Motion m = make_motion(o);
  auto f = make(s);
  f->initialise(still_at(m.q0));
  double worst = std::abs(f->estimate().q.norm() - 1.0);
  std::size_t worst_step = 0;
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    const double err = std::abs(f->step(m.inputs[i]).q.norm() - 1.0);
    if (!(err <= worst)) {
      worst = err;
      worst_step = i;
    }
  }
  EXPECT_LT(worst, 1e-6) << "|q| - 1 reaches " << worst << " at step " << worst_step << " of "
                         << m.inputs.size() << " (200 s of random motion)";
}

void check_covariance(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 5000;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.05;
  o.seed = 12;
  const internal::Motion m = make_motion(o);
  auto f = make(s);
  ASSERT_TRUE(run_motion(*f, m));
  const auto P = f->covariance();
  ASSERT_EQ(P.rows(), P.cols()) << "the covariance is not square";
  if (P.size() == 0) return;  // a filter without a covariance (e.g. a complementary filter)
  ASSERT_TRUE(P.allFinite()) << "the covariance has non-finite entries after 5000 steps";
  const double scale = std::max(1.0, P.cwiseAbs().maxCoeff());
  EXPECT_LE((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-9 * scale)
      << "the covariance is not symmetric";
  EXPECT_GE(P.diagonal().minCoeff(), -1e-12 * scale) << "negative variance on the diagonal";
}

void check_time_steps(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 5000;
  o.dt_min = 0.001;
  o.dt_max = 0.04;
  o.rate_amplitude = 1.0;
  o.seed = 13;
  const internal::Motion m = make_motion(o);
  auto f = make(s);
  ASSERT_TRUE(run_motion(*f, m));
  const double err = tilt_error(f->estimate().q, m.truth.back());
  EXPECT_LT(err, 10.0 * kDeg) << "with time steps between 1 and 40 ms the tilt error reaches "
                              << err / kDeg << " deg over " << o.steps << " steps";
  // A time step that is not positive and finite does nothing and is flagged.
  const Quat before = f->estimate().q;
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {0.0, -0.01, std::nan(""), inf}) {
    FilterInput in = m.inputs.back();
    in.dt = bad;
    const SegmentEstimate& e = f->step(in);
    EXPECT_TRUE(e.diagnostics.flags.has(FilterFlag::kBadTimeStep))
        << "dt = " << bad << " is not flagged";
    EXPECT_TRUE(e.q.coeffs() == before.coeffs())
        << "dt = " << bad << " changed the orientation (the step must do nothing)";
  }
}

void check_missing(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 900;
  o.seed = 14;
  const internal::Motion m = make_motion(o);
  auto f = make(s);
  f->initialise(still_at(m.q0));
  const Vec3 nan3 = Vec3::Constant(kMissing);
  const Vec3 inf3(INFINITY, 0.0, 0.0);
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    FilterInput in = m.inputs[i];
    FilterFlags expect;
    std::string what = "a good sample";
    if (i >= 300 && i < 600) {
      switch (i % 6) {
        case 0:
          in.gyr = nan3, expect = FilterFlag::kGyrMissing, what = "a NaN gyroscope sample";
          break;
        case 1:
          in.acc = nan3, expect = FilterFlag::kAccMissing, what = "a NaN accelerometer sample";
          break;
        case 2:
          in.mag = nan3, what = "a NaN magnetometer sample";
          expect = f->uses_magnetometer() ? FilterFlags(FilterFlag::kMagMissing) : FilterFlags();
          break;
        case 3:
          in.gyr.y() = kMissing, expect = FilterFlag::kGyrMissing, what = "one NaN gyroscope axis";
          break;
        case 4:
          in.acc = inf3, expect = FilterFlag::kAccMissing,
          what = "an infinite accelerometer sample";
          break;
        default:
          in.gyr = in.acc = in.mag = nan3,
          expect = FilterFlag::kGyrMissing | FilterFlag::kAccMissing;
          what = "an all-NaN sample";
          break;
      }
    }
    const SegmentEstimate& e = f->step(in);
    if (!internal::finite(e.q) || !e.omega.allFinite()) {
      ADD_FAILURE() << what << " at step " << i << " made the state non-finite";
      return;
    }
    if (!e.diagnostics.flags.contains(expect)) {
      ADD_FAILURE() << what << " at step " << i << " is not flagged (flags "
                    << e.diagnostics.flags.bits() << ", expected bits " << expect.bits() << ")";
      return;
    }
  }
  ASSERT_TRUE(f->covariance().allFinite()) << "missing samples made the covariance non-finite";
  const double err = tilt_error(f->estimate().q, m.truth.back());
  EXPECT_LT(err, 10.0 * kDeg) << "300 steps after the missing samples the tilt error is "
                              << err / kDeg << " deg";
}

/// Runs the motion and records every estimate.
std::vector<SegmentEstimate> record(Filter& f, const internal::Motion& m) {
  std::vector<SegmentEstimate> out;
  out.reserve(m.inputs.size());
  f.initialise(still_at(m.q0));
  for (const FilterInput& in : m.inputs) out.push_back(f.step(in));
  return out;
}

bool same(const SegmentEstimate& a, const SegmentEstimate& b) {
  return a.q.coeffs() == b.q.coeffs() && a.omega == b.omega && a.omega_dot == b.omega_dot;
}

/// dt honoured: the same motion sampled at 100 Hz and at 250 Hz (exact readings) gives the same
/// orientation at the instants both rates share. A filter that integrates a fixed step instead
/// of the dt it is given turns 2.5 times too far at 250 Hz.
void check_rate_independence(const Subject<Filter>& s) {
  MotionOptions slow;
  slow.steps = 1500;  // 15 s at 100 Hz
  slow.dt_min = slow.dt_max = 0.01;
  slow.rate_amplitude = 1.5;
  slow.seed = 31;
  MotionOptions fast = slow;  // the same seed: the same rates and start (no noise)
  fast.steps = 3750;          // 15 s at 250 Hz
  fast.dt_min = fast.dt_max = 0.004;
  const internal::Motion ms = make_motion(slow);
  const internal::Motion mf = make_motion(fast);
  const auto rs = record(*make(s), ms);
  const auto rf = record(*make(s), mf);
  double worst = 0.0, worst_t = 0.0, worst_truth = 0.0;
  for (std::size_t k = 1; 5 * k <= rf.size(); ++k) {  // t = 0.02 k: step 2k (100 Hz), 5k (250 Hz)
    const Quat& a = rs[2 * k - 1].q;
    const Quat& b = rf[5 * k - 1].q;
    if (!internal::finite(a) || !internal::finite(b)) {
      ADD_FAILURE() << "non-finite estimate at t = " << 0.02 * static_cast<double>(k) << " s";
      return;
    }
    const double d = angle_between(a.normalized(), b.normalized());
    if (d > worst) {
      worst = d;
      worst_t = 0.02 * static_cast<double>(k);
      worst_truth = angle_between(ms.truth[2 * k - 1], mf.truth[5 * k - 1]);
    }
  }
  auto deg = [](double rad) { return std::round(rad / kDeg * 100.0) / 100.0; };
  EXPECT_LT(worst, 3.0 * kDeg)
      << "the same motion sampled at 100 Hz and at 250 Hz gives orientations " << deg(worst)
      << " deg apart at t = " << worst_t << " s (the true ones are " << deg(worst_truth)
      << " deg apart): the filter does not integrate over the dt it is given (a fixed time "
         "step?)";
}

/// A zero accelerometer sample (free fall, a sensor reading zeros) is finite but has no
/// direction: a filter that uses only its direction must not divide by its norm (filter.hpp);
/// whatever the filter does with it, the state stays finite and the tilt recovers.
void check_zero_accelerometer(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 900;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.05;
  o.seed = 32;
  const internal::Motion m = make_motion(o);
  auto f = make(s);
  f->initialise(still_at(m.q0));
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    FilterInput in = m.inputs[i];
    if (i >= 300 && i < 360) in.acc = i % 2 == 0 ? Vec3::Zero() : Vec3(1e-300, 0.0, 0.0);
    const SegmentEstimate& e = f->step(in);
    if (!internal::finite(e.q) || !e.omega.allFinite() || !e.omega_dot.allFinite()) {
      ADD_FAILURE() << "a zero accelerometer sample [" << in.acc.transpose() << "] at step " << i
                    << " made the state non-finite: the filter divides by |acc| (a zero-norm "
                       "sample has no direction: flag it kAccMissing and do not use it)";
      return;
    }
  }
  ASSERT_TRUE(f->covariance().allFinite())
      << "zero accelerometer samples made the covariance non-finite";
  const double err = tilt_error(f->estimate().q, m.truth.back());
  EXPECT_LT(err, 10.0 * kDeg) << "540 steps after the zero accelerometer samples the tilt error is "
                              << err / kDeg << " deg";
}

void check_determinism(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 2000;
  o.gyr_noise = 0.02;
  o.acc_noise = 0.1;
  o.mag_noise = 1.0;
  o.seed = 15;
  internal::Motion m = make_motion(o);
  for (std::size_t i = 100; i < m.inputs.size(); i += 97) m.inputs[i].acc.x() = kMissing;
  auto a = make(s);
  auto b = make(s);
  const auto ra = record(*a, m);
  const auto rb = record(*b, m);
  for (std::size_t i = 0; i < ra.size(); ++i) {
    if (!same(ra[i], rb[i])) {
      ADD_FAILURE() << "two instances given the same input differ at step " << i;
      return;
    }
  }
  // initialise() again restarts the filter: the same input gives the same output once more.
  const auto again = record(*a, m);
  for (std::size_t i = 0; i < ra.size(); ++i) {
    if (!same(ra[i], again[i])) {
      ADD_FAILURE() << "after a second initialise() the same input gives another output at step "
                    << i << " (initialise must restart the filter)";
      return;
    }
  }
}

/// The concurrency rule (plugin.hpp): instances share no mutable state, so two of them stepped
/// alternately on one thread, or at the same time on two threads, give exactly what each gives
/// alone.
void check_concurrency(const Subject<Filter>& s) {
  MotionOptions oa;
  oa.steps = 2000;
  oa.gyr_noise = 0.02;
  oa.acc_noise = 0.1;
  oa.mag_noise = 1.0;
  oa.seed = 21;
  MotionOptions ob = oa;
  ob.seed = 22;
  ob.rate_amplitude = 2.0 * oa.rate_amplitude;
  const internal::Motion ma = make_motion(oa);
  const internal::Motion mb = make_motion(ob);
  const std::size_t steps = std::min(ma.inputs.size(), mb.inputs.size());
  const auto alone_a = record(*make(s), ma);
  const auto alone_b = record(*make(s), mb);

  // Alternately, on this thread.
  {
    auto a = make(s);
    auto b = make(s);
    a->initialise(still_at(ma.q0));
    b->initialise(still_at(mb.q0));
    for (std::size_t i = 0; i < steps; ++i) {
      const bool da = !same(a->step(ma.inputs[i]), alone_a[i]);
      const bool db = !same(b->step(mb.inputs[i]), alone_b[i]);
      if (da || db) {
        ADD_FAILURE() << "two instances stepped alternately on one thread differ from the same "
                         "runs made one after the other, at step "
                      << i
                      << ": the plugin keeps mutable state shared across instances (static "
                         "or global data), which plugin.hpp forbids";
        return;
      }
    }
  }

  // At the same time, on two threads, meeting every few steps so that their steps interleave.
  std::vector<SegmentEstimate> thread_a(steps);
  std::vector<SegmentEstimate> thread_b(steps);
  std::barrier sync(2);
  constexpr std::size_t kMeetEvery = 8;
  auto run = [&](const internal::Motion& m, std::vector<SegmentEstimate>* out, Caught* caught) {
    auto f = make(s);
    *caught = catch_all([&] {
      f->initialise(still_at(m.q0));
      for (std::size_t i = 0; i < steps; ++i) {
        if (i % kMeetEvery == 0) sync.arrive_and_wait();
        (*out)[i] = f->step(m.inputs[i]);
      }
    });
    if (caught->outcome != Caught::Outcome::kReturned) sync.arrive_and_drop();
  };
  Caught ca;
  Caught cb;
  std::thread ta(run, std::cref(ma), &thread_a, &ca);
  std::thread tb(run, std::cref(mb), &thread_b, &cb);
  ta.join();
  tb.join();
  ASSERT_EQ(ca.outcome, Caught::Outcome::kReturned) << "stepping on a thread " << describe(ca);
  ASSERT_EQ(cb.outcome, Caught::Outcome::kReturned) << "stepping on a thread " << describe(cb);
  for (std::size_t i = 0; i < steps; ++i) {
    if (!same(thread_a[i], alone_a[i]) || !same(thread_b[i], alone_b[i])) {
      ADD_FAILURE() << "two instances stepped at the same time on two threads differ from the "
                       "same runs made one after the other, at step "
                    << i << ": distinct instances must be able to run concurrently (plugin.hpp)";
      return;
    }
  }
}

void check_no_allocation(const Subject<Filter>& s) {
  if (!internal::allocation_counting_ready()) return;
  MotionOptions o;
  o.steps = 1200;
  o.gyr_noise = 0.01;
  o.seed = 16;
  internal::Motion m = make_motion(o);
  for (std::size_t i = 300; i < m.inputs.size(); i += 50) m.inputs[i].gyr.x() = kMissing;
  for (std::size_t i = 325; i < m.inputs.size(); i += 50) m.inputs[i].acc.z() = kMissing;
  m.inputs[400].dt = 0.0;
  auto f = make(s);
  f->initialise(still_at(m.q0));
  for (std::size_t i = 0; i < 10; ++i) f->step(m.inputs[i]);
  const std::uint64_t before = internal::allocations_now();
  double sum = 0.0;
  for (std::size_t i = 10; i < m.inputs.size(); ++i) {
    const double w = f->step(m.inputs[i]).q.w();
    sum += w + f->estimate().omega.x() + f->covariance().sum();
  }
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in " << m.inputs.size() - 10
                       << " calls of step() (none allowed: operator new and malloc, calloc, "
                          "realloc, posix_memalign are counted: e.g. an Eigen dynamic-size "
                          "matrix or vector, or a std::vector that grows)";
  EXPECT_TRUE(std::isfinite(sum)) << "non-finite estimates during the allocation check";
}

void check_errors(const Subject<Filter>& s) {
  internal::check_factory_errors(s);
  auto f = make(s);
  FilterInput in;
  in.gyr = Vec3::Zero();
  in.acc = Vec3(0.0, kGravity, 0.0);
  const Caught early = catch_all([&] { (void)f->step(in); });
  EXPECT_NE(early.type.find("UsageError"), std::string::npos)
      << "step() before initialise() " << describe(early) << " instead of a kinfuse::UsageError";
  StillPeriod bad;
  const Caught no_acc = catch_all([&] { f->initialise(bad); });
  EXPECT_NE(no_acc.type.find("DataError"), std::string::npos)
      << "initialise() with no finite accelerometer mean " << describe(no_acc)
      << " instead of a kinfuse::DataError";
  EXPECT_FALSE(no_acc.message.empty() && no_acc.outcome == Caught::Outcome::kSdkError)
      << "a kinfuse error without a message";
}

// --- the OrientationCorrectable capability (orientation_correction.hpp) ----------------------

/// A filter of the subject run over 3 s of random motion, with its correction capability;
/// nullptr capability (the checks below then have nothing to check) if it has none.
struct Corrected {
  std::shared_ptr<Filter> filter;
  OrientationCorrectable* cap = nullptr;
};

Corrected corrected_after_motion(const Subject<Filter>& s) {
  MotionOptions o;
  o.steps = 300;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.05;
  o.seed = 21;
  const internal::Motion m = make_motion(o);
  Corrected c;
  c.filter = make(s);
  if (!run_motion(*c.filter, m)) return c;
  c.cap = orientation_correction(*c.filter);
  return c;
}

/// The rotation from `a` to `b` as an Earth-frame rotation vector: b = exp(v) ⊗ a.
Vec3 world_rotation(const Quat& a, const Quat& b) {
  Quat d = b * a.conjugate();
  if (d.w() < 0.0) d.coeffs() *= -1.0;
  const Eigen::AngleAxisd aa(d);
  return aa.angle() * aa.axis();
}

bool symmetric_psd(const Mat3& S) {
  if (!S.allFinite()) return false;
  const double scale = std::max(1e-300, S.cwiseAbs().maxCoeff());
  if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  const Eigen::SelfAdjointEigenSolver<Mat3> es(S);
  return es.eigenvalues().minCoeff() >= -1e-12 * scale;
}

void check_correction_huge_variance(const Subject<Filter>& s) {
  Corrected c = corrected_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no OrientationCorrectable capability (optional)";
  const Quat before = c.filter->estimate().q;
  OrientationCorrection h;
  h.kind = OrientationCorrection::Kind::kHeading;
  h.heading = 0.3;
  h.heading_variance = 1e12;
  ASSERT_TRUE(c.cap->correct_orientation(h)) << "a valid heading correction was refused";
  OrientationCorrection r;
  r.kind = OrientationCorrection::Kind::kRotation;
  r.rotation = Vec3(0.2, -0.3, 0.1);
  r.covariance = 1e12 * Mat3::Identity();
  ASSERT_TRUE(c.cap->correct_orientation(r)) << "a valid rotation correction was refused";
  EXPECT_LT(angle_between(before, c.filter->estimate().q), 1e-6)
      << "corrections with a variance of 1e12 rad^2 moved the orientation";
}

void check_correction_tiny_variance(const Subject<Filter>& s) {
  Corrected c = corrected_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no OrientationCorrectable capability (optional)";
  const Mat3 S = c.cap->orientation_covariance();
  ASSERT_TRUE(symmetric_psd(S)) << "orientation_covariance() is not symmetric PSD:\n" << S;
  // Heading: the world-frame rotation of the estimate about Earth Y is psi.
  if (S(1, 1) > 1e-10) {
    const Quat before = c.filter->estimate().q;
    OrientationCorrection h;
    h.kind = OrientationCorrection::Kind::kHeading;
    h.heading = 0.05;
    h.heading_variance = 1e-6 * S(1, 1);
    ASSERT_TRUE(c.cap->correct_orientation(h));
    const Vec3 v = world_rotation(before, c.filter->estimate().q);
    EXPECT_NEAR(v.y(), 0.05, 0.02 * 0.05) << "a heading correction of 0.05 rad with a tiny "
                                             "variance turned the estimate about Earth Y by "
                                          << v.y() << " rad";
  }
  // Full rotation, where every direction has variance.
  const Mat3 S2 = c.cap->orientation_covariance();
  if (Eigen::SelfAdjointEigenSolver<Mat3>(S2).eigenvalues().minCoeff() > 1e-10) {
    const Quat before = c.filter->estimate().q;
    OrientationCorrection r;
    r.kind = OrientationCorrection::Kind::kRotation;
    r.rotation = Vec3(0.03, -0.02, 0.04);
    r.covariance = 1e-6 * S2.diagonal().minCoeff() * Mat3::Identity();
    ASSERT_TRUE(c.cap->correct_orientation(r));
    const Vec3 v = world_rotation(before, c.filter->estimate().q);
    EXPECT_LT((v - r.rotation).norm(), 0.02 * r.rotation.norm())
        << "a rotation correction [0.03, -0.02, 0.04] rad with a tiny variance moved the "
           "estimate by ["
        << v.transpose() << "] rad";
  }
  EXPECT_LT(std::abs(c.filter->estimate().q.norm() - 1.0), 1e-6) << "|q| != 1 after a correction";
}

void check_correction_covariance(const Subject<Filter>& s) {
  Corrected c = corrected_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no OrientationCorrectable capability (optional)";
  const Mat3 S0 = c.cap->orientation_covariance();
  ASSERT_TRUE(symmetric_psd(S0)) << "orientation_covariance() is not symmetric PSD:\n" << S0;
  OrientationCorrection h;
  h.heading = 0.1;
  h.heading_variance = std::max(1e-8, S0(1, 1));
  ASSERT_TRUE(c.cap->correct_orientation(h));
  const Mat3 S1 = c.cap->orientation_covariance();
  EXPECT_TRUE(symmetric_psd(S1)) << "not symmetric PSD after a correction:\n" << S1;
  EXPECT_LE(S1.trace(), S0.trace() * (1.0 + 1e-9) + 1e-15) << "a correction increased the trace";
  if (S0(1, 1) > 1e-10) {
    EXPECT_LT(S1(1, 1), S0(1, 1)) << "a heading correction did not reduce the heading variance";
  }
  const auto P = c.filter->covariance();
  if (P.size() > 0) {
    EXPECT_TRUE(P.allFinite());
    EXPECT_LE((P - P.transpose()).cwiseAbs().maxCoeff(),
              1e-9 * std::max(1.0, P.cwiseAbs().maxCoeff()))
        << "covariance() is not symmetric after a correction";
  }
}

void check_correction_no_allocation(const Subject<Filter>& s) {
  if (!internal::allocation_counting_ready()) return;
  Corrected c = corrected_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no OrientationCorrectable capability (optional)";
  OrientationCorrection h;
  h.heading = 0.01;
  h.heading_variance = 1e-3;
  OrientationCorrection r;
  r.kind = OrientationCorrection::Kind::kRotation;
  r.rotation = Vec3(0.01, 0.0, -0.01);
  r.covariance = 1e-3 * Mat3::Identity();
  const std::uint64_t before = internal::allocations_now();
  double sum = 0.0;
  for (int i = 0; i < 50; ++i) {
    sum += c.cap->orientation_covariance().trace();
    c.cap->correct_orientation(h);
    c.cap->correct_orientation(r);
  }
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in 100 corrections (none allowed)";
  EXPECT_TRUE(std::isfinite(sum));
}

void check_correction_bad_refused(const Subject<Filter>& s) {
  Corrected c = corrected_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no OrientationCorrectable capability (optional)";
  const Quat before = c.filter->estimate().q;
  OrientationCorrection bad;
  bad.heading = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(c.cap->correct_orientation(bad)) << "a NaN heading was accepted";
  bad.heading = 0.1;
  bad.heading_variance = 0.0;
  EXPECT_FALSE(c.cap->correct_orientation(bad)) << "a zero heading variance was accepted";
  bad.heading_variance = -1.0;
  EXPECT_FALSE(c.cap->correct_orientation(bad)) << "a negative heading variance was accepted";
  OrientationCorrection r;
  r.kind = OrientationCorrection::Kind::kRotation;
  r.rotation = Vec3(0.1, 0.0, 0.0);
  r.covariance = Mat3::Identity();
  r.covariance(0, 0) = -1.0;
  EXPECT_FALSE(c.cap->correct_orientation(r)) << "a covariance that is not PD was accepted";
  r.covariance = Mat3::Identity();
  r.covariance(0, 1) = 0.5;
  EXPECT_FALSE(c.cap->correct_orientation(r)) << "an asymmetric covariance was accepted";
  r.covariance = Mat3::Identity();
  r.rotation.x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(c.cap->correct_orientation(r)) << "an infinite rotation was accepted";
  EXPECT_EQ(angle_between(before, c.filter->estimate().q), 0.0)
      << "a refused correction changed the orientation";
  auto fresh = make(s);
  if (OrientationCorrectable* cap = orientation_correction(*fresh)) {
    OrientationCorrection h;
    EXPECT_FALSE(cap->correct_orientation(h)) << "a correction before initialise() was accepted";
  }
}

/// A filter of the subject after 3 s of random motion with its heading-shift capability
/// (nullptr if it has none).
struct Shifted {
  std::shared_ptr<Filter> filter;
  HeadingShiftable* cap = nullptr;
};

Shifted shifted_after_motion(const Subject<Filter>& s) {
  Corrected c = corrected_after_motion(s);
  Shifted out;
  out.filter = c.filter;
  if (out.filter != nullptr) out.cap = heading_shift(*out.filter);
  return out;
}

void check_heading_shift(const Subject<Filter>& s) {
  Shifted c = shifted_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no HeadingShiftable capability (optional)";
  OrientationCorrectable* corr = orientation_correction(*c.filter);
  const Quat before = c.filter->estimate().q;
  const Mat3 S0 = corr != nullptr ? corr->orientation_covariance() : Mat3::Zero();
  const double psi = 0.2;
  ASSERT_TRUE(c.cap->shift_heading(psi)) << "a valid heading shift was refused";
  const Quat after = c.filter->estimate().q;
  const Vec3 v = world_rotation(before, after);
  EXPECT_LT((v - Vec3(0.0, psi, 0.0)).norm(), 1e-9)
      << "a heading shift of 0.2 rad turned the estimate by [" << v.transpose()
      << "] rad (Earth frame)";
  EXPECT_LT(std::abs(after.norm() - 1.0), 1e-9) << "|q| != 1 after a heading shift";
  if (corr != nullptr) {
    const Mat3 R = Eigen::AngleAxisd(psi, Vec3::UnitY()).toRotationMatrix();
    const Mat3 S1 = corr->orientation_covariance();
    const double scale = std::max(1e-300, S0.cwiseAbs().maxCoeff());
    EXPECT_LT((S1 - R * S0 * R.transpose()).cwiseAbs().maxCoeff(), 1e-9 * scale)
        << "a heading shift did not carry the orientation covariance along (no information may "
           "be added or removed):\nbefore\n"
        << S0 << "\nafter\n"
        << S1;
  }
  ASSERT_TRUE(c.cap->shift_heading(-psi));
  EXPECT_LT(angle_between(before, c.filter->estimate().q), 1e-9)
      << "a shift and the opposite shift did not restore the estimate";
}

void check_heading_shift_commutes_with_step(const Subject<Filter>& s) {
  // Two filters on the same motion; one is turned by psi half-way. With no Earth-frame input
  // (no a1), every later estimate must be the other's turned by psi: a state part the shift
  // forgot (a derivative of q, an Earth-frame mean) shows up as a difference.
  MotionOptions o;
  o.steps = 600;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.05;
  o.mag_noise = 0.1;
  o.seed = 23;
  const internal::Motion m = make_motion(o);
  auto a = make(s);
  auto b = make(s);
  HeadingShiftable* cap = heading_shift(*b);
  if (cap == nullptr) GTEST_SKIP() << "no HeadingShiftable capability (optional)";
  a->initialise(still_at(m.q0));
  b->initialise(still_at(m.q0));
  const double psi = 0.3;
  double worst = 0.0;
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    const Quat qa = a->step(m.inputs[i]).q;
    const Quat qb = b->step(m.inputs[i]).q;
    if (i == m.inputs.size() / 2) {
      ASSERT_TRUE(cap->shift_heading(psi));
    }
    if (i > m.inputs.size() / 2) {
      const Vec3 v = world_rotation(qa, qb);
      worst = std::max(worst, (v - Vec3(0.0, psi, 0.0)).norm());
    } else if (i < m.inputs.size() / 2) {
      worst = std::max(worst, angle_between(qa, qb));
    }
  }
  EXPECT_LT(worst, 1e-6) << "after a heading shift of 0.3 rad the estimate is not the unshifted "
                            "one turned by 0.3 rad about Earth Y: off by "
                         << worst << " rad (a part of the state was not turned with q)";
}

void check_heading_shift_bad_refused(const Subject<Filter>& s) {
  Shifted c = shifted_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no HeadingShiftable capability (optional)";
  const Quat before = c.filter->estimate().q;
  EXPECT_FALSE(c.cap->shift_heading(std::numeric_limits<double>::quiet_NaN()))
      << "a NaN heading shift was accepted";
  EXPECT_FALSE(c.cap->shift_heading(std::numeric_limits<double>::infinity()))
      << "an infinite heading shift was accepted";
  EXPECT_EQ(angle_between(before, c.filter->estimate().q), 0.0)
      << "a refused heading shift changed the orientation";
  auto fresh = make(s);
  if (HeadingShiftable* cap = heading_shift(*fresh)) {
    EXPECT_FALSE(cap->shift_heading(0.1)) << "a heading shift before initialise() was accepted";
  }
}

void check_heading_shift_no_allocation(const Subject<Filter>& s) {
  if (!internal::allocation_counting_ready()) return;
  Shifted c = shifted_after_motion(s);
  if (c.cap == nullptr) GTEST_SKIP() << "no HeadingShiftable capability (optional)";
  const std::uint64_t before = internal::allocations_now();
  for (int i = 0; i < 50; ++i) c.cap->shift_heading(i % 2 == 0 ? 0.01 : -0.01);
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in 50 heading shifts (none allowed)";
}

// ---------------------------------------------------------------------------------------------
// The optional Smoothable capability (smoothing.hpp).

/// The backward pass of `m` from the end state of `forward` (run over m already): a fresh
/// instance started with reversed_start() and continue_reversed(), stepped over the
/// time-reversed inputs (gyroscope negated, dt of the later sample). est[i] is its estimate at
/// sample i (the last one: the forward end state).
std::vector<OrientationEstimate> backward_pass(const Subject<Filter>& s, Filter& forward,
                                               const std::vector<FilterInput>& inputs) {
  Smoothable* fs = smoothing(forward);
  auto b = make(s);
  Smoothable* bs = smoothing(*b);
  std::vector<OrientationEstimate> est(inputs.size());
  b->initialise(fs->reversed_start());
  EXPECT_TRUE(bs->continue_reversed(forward)) << "continue_reversed() refused its own forward pass";
  est.back() = {b->estimate().q, bs->smoothing_covariance()};
  for (std::size_t i = inputs.size() - 1; i-- > 0;) {
    FilterInput in = inputs[i];
    in.gyr = -inputs[i].gyr;
    in.dt = inputs[i + 1].dt;
    est[i] = {b->step(in).q, bs->smoothing_covariance()};
  }
  return est;
}

void check_smoothing_covariance(const Subject<Filter>& s) {
  auto f = make(s);
  Smoothable* cap = smoothing(*f);
  if (cap == nullptr) GTEST_SKIP() << "no Smoothable capability (optional)";
  MotionOptions o;
  o.steps = 1500;
  o.gyr_noise = 0.01;
  o.acc_noise = 0.1;
  o.mag_noise = 0.5;
  const internal::Motion m = make_motion(o);
  f->initialise(still_at(m.q0));
  ASSERT_TRUE(symmetric_psd(cap->smoothing_covariance())) << "not PSD after initialise()";
  std::uint64_t allocations = 0;
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    f->step(m.inputs[i]);
    const std::uint64_t before = internal::allocations_now();
    const Mat3 P = cap->smoothing_covariance();
    allocations += internal::allocations_now() - before;
    ASSERT_TRUE(symmetric_psd(P)) << "smoothing_covariance() is not finite symmetric PSD at step "
                                  << i << ":\n"
                                  << P;
  }
  if (internal::allocation_counting_ready()) {
    EXPECT_EQ(allocations, 0u) << allocations << " heap allocations in smoothing_covariance()";
  }
}

void check_reversed_pass(const Subject<Filter>& s) {
  {
    auto probe = make(s);
    if (smoothing(*probe) == nullptr) GTEST_SKIP() << "no Smoothable capability (optional)";
  }
  // Noiseless, gyroscope only (accelerometer and magnetometer missing): every filter integrates
  // the same rate over the same interval in both directions.
  MotionOptions o;
  o.steps = 1500;
  internal::Motion m = make_motion(o);
  for (FilterInput& in : m.inputs) {
    in.acc.setConstant(kMissing);
    in.mag.setConstant(kMissing);
  }
  auto f = make(s);
  f->initialise(still_at(m.q0));
  std::vector<Quat> qf;
  for (const FilterInput& in : m.inputs) qf.push_back(f->step(in).q);
  const std::vector<OrientationEstimate> b = backward_pass(s, *f, m.inputs);
  double worst = 0.0;
  for (std::size_t i = 0; i < qf.size(); ++i) worst = std::max(worst, angle_between(qf[i], b[i].q));
  EXPECT_LT(worst, kReversedGyroOnlyTolerance)
      << "gyroscope only, noiseless: the backward pass departs from the forward one by " << worst
      << " rad";
  // Noiseless with every sensor: the corrections lag in either direction, within 0.05 rad.
  const internal::Motion full = make_motion(o);
  auto g = make(s);
  g->initialise(still_at(full.q0));
  qf.clear();
  for (const FilterInput& in : full.inputs) qf.push_back(g->step(in).q);
  const std::vector<OrientationEstimate> c = backward_pass(s, *g, full.inputs);
  worst = 0.0;
  for (std::size_t i = 0; i < qf.size(); ++i) worst = std::max(worst, angle_between(qf[i], c[i].q));
  EXPECT_LT(worst, 0.05) << "noiseless: the backward pass departs from the forward one by " << worst
                         << " rad";
}

void check_smoothed_not_worse(const Subject<Filter>& s) {
  {
    auto probe = make(s);
    if (smoothing(*probe) == nullptr) GTEST_SKIP() << "no Smoothable capability (optional)";
  }
  MotionOptions o;
  o.steps = 3000;
  o.gyr_noise = 0.02;
  o.acc_noise = 0.2;
  o.mag_noise = 1.0;
  o.seed = 5;
  internal::Motion m = make_motion(o);
  const Vec3 bias(0.01, -0.008, 0.006);  // rad/s
  for (FilterInput& in : m.inputs) in.gyr += bias;
  auto f = make(s);
  Smoothable* cap = smoothing(*f);
  f->initialise(still_at(m.q0));
  std::vector<OrientationEstimate> fwd;
  for (const FilterInput& in : m.inputs)
    fwd.push_back({f->step(in).q, cap->smoothing_covariance()});
  const std::vector<OrientationEstimate> bwd = backward_pass(s, *f, m.inputs);
  double causal = 0.0, smoothed = 0.0;
  for (std::size_t i = 0; i < fwd.size(); ++i) {
    const double c = angle_between(fwd[i].q, m.truth[i]);
    const double sm = angle_between(fuse_two_filter(fwd[i], bwd[i]).q, m.truth[i]);
    causal += c * c;
    smoothed += sm * sm;
  }
  causal = std::sqrt(causal / fwd.size());
  smoothed = std::sqrt(smoothed / fwd.size());
  EXPECT_LE(smoothed, causal) << "the smoothed estimate (rms " << smoothed
                              << " rad) is worse than the causal one (" << causal << " rad)";
}

void check_smoothing_errors(const Subject<Filter>& s) {
  auto f = make(s);
  Smoothable* cap = smoothing(*f);
  if (cap == nullptr) GTEST_SKIP() << "no Smoothable capability (optional)";
  const Caught c = catch_all([&] { (void)cap->reversed_start(); });
  EXPECT_NE(c.type.find("UsageError"), std::string::npos)
      << "reversed_start() before initialise() " << describe(c) << " instead of a UsageError";
}

}  // namespace

void register_checks(const Subject<Filter>& subject) {
  internal::register_common_checks<Filter>(subject, [](const std::shared_ptr<Filter>& f) {
    f->initialise(still_at(Quat::Identity()));
    FilterInput in;
    in.dt = 0.01;
    in.gyr = Vec3(0.1, 0.2, 0.3);
    in.acc = Vec3(0.0, kGravity, 0.0);
    in.mag = internal::check_earth_field();
    for (int i = 0; i < 5; ++i) f->step(in);
  });
  const auto s = std::make_shared<const Subject<Filter>>(subject);
  const std::string suite = internal::suite_of(s->manifest);
  auto add = [&](const char* name, void (*check)(const Subject<Filter>&)) {
    detail::register_check(suite, name, [s, check] { check(*s); });
  };
  add("errors_are_sdk_errors_with_messages", check_errors);
  add("startup_consistent_with_gravity_and_field", check_startup);
  add("quaternion_stays_unit", check_unit);
  add("covariance_stays_symmetric_and_finite", check_covariance);
  add("varying_time_steps_handled", check_time_steps);
  add("missing_measurements_do_not_poison_state", check_missing);
  add("same_motion_at_two_rates_agrees", check_rate_independence);
  add("zero_accelerometer_does_not_poison_state", check_zero_accelerometer);
  add("same_input_gives_same_output", check_determinism);
  add("concurrent_instances_match_sequential", check_concurrency);
  add("no_heap_allocation_in_step", check_no_allocation);
  // The optional OrientationCorrectable capability (nothing to check for a filter without it).
  add("correction_with_huge_variance_changes_nothing", check_correction_huge_variance);
  add("correction_with_tiny_variance_applies_rotation", check_correction_tiny_variance);
  add("orientation_covariance_stays_psd", check_correction_covariance);
  add("no_heap_allocation_in_correction", check_correction_no_allocation);
  add("bad_corrections_refused", check_correction_bad_refused);
  // The optional HeadingShiftable capability (SDK 1.2).
  add("heading_shift_turns_without_information", check_heading_shift);
  add("heading_shift_commutes_with_step", check_heading_shift_commutes_with_step);
  add("bad_heading_shifts_refused", check_heading_shift_bad_refused);
  add("no_heap_allocation_in_heading_shift", check_heading_shift_no_allocation);
  // The optional Smoothable capability (SDK 2.2).
  add("smoothing_covariance_stays_psd", check_smoothing_covariance);
  add("reversed_pass_retraces_forward", check_reversed_pass);
  add("smoothed_estimate_not_worse_than_causal", check_smoothed_not_worse);
  add("reversed_start_errors_are_sdk_errors", check_smoothing_errors);
}

}  // namespace kinfuse::conformance
