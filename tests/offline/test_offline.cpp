// Smoothed runs (offline.hpp) with the in-tree filters on an analytic motion with a known answer:
// a free rigid body turning about its IMU centre (no translation), so that its specific force is
// gravity seen in the body frame and its true orientation is known at every sample.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/smoothing.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/offline.hpp"
#include "kinfuse_core/topology.hpp"
#include "kinfuse_test/alloc_counter.hpp"

namespace kinfuse::core {
namespace {

constexpr double kDt = 0.01;
constexpr double kStill = 2.0;  // s of rest at the start

/// The Earth field of the recordings (Y up, X along its horizontal part), uT.
Vec3 earth_field() {
  const double dip = 0.9;
  return 50.0 * Vec3(std::cos(dip), -std::sin(dip), 0.0);
}

/// What the driver adds to the exact samples.
struct Impairments {
  double gyr_noise = 0.0, acc_noise = 0.0, mag_noise = 0.0;  // standard deviations
  Vec3 gyr_bias = Vec3::Zero();                              // rad/s
  bool gaps = false;         // NaN gyroscope, accelerometer and magnetometer stretches
  bool disturbance = false;  // the field turned by 60 deg for 5 s
  bool spike = false;        // one gyroscope sample far beyond any range
};

/// A body at rest for kStill s, then turning with a smooth rate (three sinusoids per axis).
class BodyDriver : public SensorDriver {
 public:
  BodyDriver(double seconds, Impairments imp, unsigned seed = 3)
      : rows_(static_cast<int>(seconds / kDt)), imp_(imp), rng_(seed) {
    layout_.imu_sources = {"imu"};
    layout_.reference_quats = {"imu"};
  }
  void open(const std::string&) override {}
  const RecordingLayout& layout() const override { return layout_; }
  static Vec3 rate(double t) {
    if (t < kStill) return Vec3::Zero();
    const double u = t - kStill;
    return Vec3(0.9 * std::sin(1.3 * u) + 0.4 * std::sin(3.1 * u),
                1.2 * std::sin(0.7 * u + 0.5) + 0.3 * std::sin(2.3 * u),
                0.8 * std::sin(1.7 * u + 1.0) + 0.5 * std::sin(0.4 * u));
  }
  bool read(Frame& f) override {
    if (row_ == rows_) return false;
    const double t = kDt * row_;
    if (row_ > 0) {  // exact over the step with the midpoint rate
      const Vec3 w = rate(t - 0.5 * kDt);
      if (w.norm() > 0.0) q_ = (q_ * Quat(Eigen::AngleAxisd(w.norm() * kDt, w.normalized())));
      q_.normalize();
    }
    std::normal_distribution<double> n(0.0, 1.0);
    auto noise = [&](double sd) {
      const double x = n(rng_), y = n(rng_), z = n(rng_);
      return Vec3(sd * x, sd * y, sd * z);
    };
    f.t = t;
    ImuSample& s = f.imus[0];
    s.gyr = rate(t) + imp_.gyr_bias + noise(imp_.gyr_noise);
    s.acc = rotate_inverse(q_, -gravity_earth()) + noise(imp_.acc_noise);
    const bool disturbed = imp_.disturbance && t >= 20.0 && t < 25.0;
    const Vec3 field =
        disturbed ? Vec3(Eigen::AngleAxisd(60.0 * M_PI / 180.0, Vec3::UnitY()) * earth_field())
                  : earth_field();
    s.mag = rotate_inverse(q_, field) + noise(imp_.mag_noise);
    if (imp_.gaps && t >= 10.0 && t < 10.5) s.gyr.setConstant(kMissing);
    if (imp_.gaps && t >= 12.0 && t < 13.0) s.acc.setConstant(kMissing);
    if (imp_.gaps && t >= 14.0 && t < 16.0) s.mag.setConstant(kMissing);
    if (imp_.spike && row_ == 1700) s.gyr = Vec3(1e9, 0.0, 0.0);
    f.reference_quats[0] = {q_, true};
    ++row_;
    return true;
  }

 private:
  RecordingLayout layout_;
  int rows_, row_ = 0;
  Impairments imp_;
  std::mt19937 rng_;
  Quat q_ = Quat::Identity();
};

Topology body_topology(const std::string& filter) {
  std::ostringstream os;
  os << "kinfuse_topology: 1\nname: body\nstartup: {still_seconds: 1.0}\n"
     << "switching: {policy: fixed, params: {root: body}}\nsegments:\n"
     << "  - {name: body, imu: imu, root: true, model: rigid, model_params: {q_si: [1, 0, 0, 0], "
        "points: {c: [0, 0, 0]}}, filter: "
     << filter << "}\njoints: []\n";
  Topology t = parse_topology(parse_config_text(os.str(), "body.yaml"));
  check_topology(t);
  return t;
}

/// One run's orientations and the truth, per output.
struct Track {
  std::vector<Quat> q, truth;
  std::vector<double> t;
  std::vector<std::string> notes;
  RunSummary summary;
};

class Smoothed : public ::testing::Test {
 protected:
  Track run(const std::string& filter, EstimationMode mode, const Impairments& imp,
            double seconds = 60.0, double lag_s = 0.2) {
    const Topology topo = body_topology(filter);
    BodyDriver driver(seconds, imp);
    BodyDriver truth(seconds, imp);
    Frame tf;
    tf.resize_for(truth.layout());
    ChainFactory make = [&] { return std::make_unique<Chain>(topo, driver.layout(), loader_); };
    std::unique_ptr<Chain> chain = make();
    Track tr;
    FunctionSink sink([&](const ChainOutput& out) {
      EXPECT_TRUE(truth.read(tf));
      EXPECT_NEAR(tf.t, out.t, 1e-12) << "outputs out of time order";
      tr.q.push_back(out.segments[0].q);
      tr.truth.push_back(tf.reference_quats[0].q);
      tr.t.push_back(out.t);
    });
    SmoothingOptions so;
    so.mode = mode;
    so.lag_s = lag_s;
    tr.summary = run_recording_smoothed(*chain, make, driver, sink, {}, so, &tr.notes);
    return tr;
  }
  PluginLoader loader_{PluginLoader::default_search_paths({KINFUSE_PLUGIN_OUTPUT_DIR})};
};

/// RMS orientation error over the outputs after `from` s, rad (the start-up frames are exact
/// for every mode: the still period sets the orientation).
double rms_error(const Track& tr, double from = 0.0) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < tr.q.size(); ++k) {
    if (tr.t[k] < from) continue;
    const double a = angle_between(tr.q[k], tr.truth[k]);
    sum += a * a;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

Impairments noisy_biased() {
  Impairments imp;
  imp.gyr_noise = 0.01;
  imp.acc_noise = 0.1;
  imp.mag_noise = 1.0;
  imp.gyr_bias = Vec3(0.02, -0.015, 0.01);
  return imp;
}

TEST_F(Smoothed, OfflineVqfIsCloserToTheTrueOrientationThanCausal) {
  const Track causal = run("vqf", EstimationMode::kCausal, noisy_biased());
  const Track offline = run("vqf", EstimationMode::kOffline, noisy_biased());
  ASSERT_EQ(causal.q.size(), offline.q.size());
  EXPECT_TRUE(offline.notes.empty());
  const double c = rms_error(causal), o = rms_error(offline);
  EXPECT_LT(o, 0.8 * c) << "offline rms " << o << " rad against causal " << c << " rad";
}

TEST_F(Smoothed, OfflineModelEkfIsCloserToTheTrueOrientationThanCausal) {
  const Track causal = run("model_ekf", EstimationMode::kCausal, noisy_biased());
  const Track offline = run("model_ekf", EstimationMode::kOffline, noisy_biased());
  ASSERT_EQ(causal.q.size(), offline.q.size());
  EXPECT_TRUE(offline.notes.empty());
  const double c = rms_error(causal), o = rms_error(offline);
  EXPECT_LT(o, 0.8 * c) << "offline rms " << o << " rad against causal " << c << " rad";
}

TEST_F(Smoothed, FixedLagIsCloserToTheTrueOrientationThanCausalAndWritesEveryFrame) {
  const Track causal = run("vqf", EstimationMode::kCausal, noisy_biased());
  const Track lag = run("vqf", EstimationMode::kFixedLag, noisy_biased(), 60.0, 0.5);
  const Track offline = run("vqf", EstimationMode::kOffline, noisy_biased());
  ASSERT_EQ(causal.q.size(), lag.q.size());
  const double c = rms_error(causal), l = rms_error(lag), o = rms_error(offline);
  EXPECT_LT(l, c) << "fixed-lag rms " << l << " rad against causal " << c << " rad";
  EXPECT_GE(l, o) << "fixed-lag rms " << l << " rad below offline " << o << " rad";
}

TEST_F(Smoothed, FixedLagAllocatesNothingPerFrameOnceStarted) {
  const Topology topo = body_topology("vqf");
  BodyDriver driver(30.0, noisy_biased());
  ChainFactory make = [&] { return std::make_unique<Chain>(topo, driver.layout(), loader_); };
  std::unique_ptr<Chain> chain = make();
  std::vector<long> counts;
  counts.reserve(4000);
  FunctionSink sink([&](const ChainOutput&) { counts.push_back(testing::allocation_count()); });
  SmoothingOptions so;
  so.mode = EstimationMode::kFixedLag;
  so.lag_s = 0.2;
  run_recording_smoothed(*chain, make, driver, sink, {}, so, nullptr);
  ASSERT_EQ(counts.size(), 3000u);
  // From the second second on (the still period and the first windows are start-up).
  for (std::size_t k = 200; k + 30 < counts.size(); ++k)
    ASSERT_EQ(counts[k + 1] - counts[k], 0)
        << "allocations between outputs " << k << " and " << k + 1;
}

TEST_F(Smoothed, CausalModeIsExactlyRunRecording) {
  const Topology topo = body_topology("vqf");
  BodyDriver d1(10.0, noisy_biased()), d2(10.0, noisy_biased());
  Chain a(topo, d1.layout(), loader_), b(topo, d2.layout(), loader_);
  std::vector<Quat> qa, qb;
  FunctionSink sa([&](const ChainOutput& o) { qa.push_back(o.segments[0].q); });
  FunctionSink sb([&](const ChainOutput& o) { qb.push_back(o.segments[0].q); });
  run_recording(a, d1, sa);
  ChainFactory make = [&] { return std::make_unique<Chain>(topo, d2.layout(), loader_); };
  run_recording_smoothed(b, make, d2, sb, {}, SmoothingOptions{}, nullptr);
  ASSERT_EQ(qa.size(), qb.size());
  for (std::size_t k = 0; k < qa.size(); ++k) ASSERT_EQ(qa[k].coeffs(), qb[k].coeffs()) << k;
}

TEST_F(Smoothed, ForwardAndBackwardPassesOfANoiselessGyroscopeRecordingAgree) {
  // With the accelerometer and magnetometer missing every filter integrates the gyroscope only;
  // the backward pass (smoothing.hpp) retraces the forward one: exactly for the filters that
  // integrate the measured rate (vqf: the rate at the interval's end; mekf: the trapezoid of
  // both ends), to 0.01 rad for model_ekf, whose rate is a state its process model (eq 17)
  // integrates by an Euler step from the start of the interval in either direction.
  for (const char* name : {"vqf", "model_ekf", "mekf"}) {
    const double tolerance = std::string(name) == "model_ekf" ? 0.01 : 1e-9;
    auto f = loader_.create<Filter>(name, RawParams{}, "test");
    auto b = loader_.create<Filter>(name, RawParams{}, "test");
    Smoothable* fs = smoothing(*f);
    Smoothable* bs = smoothing(*b);
    ASSERT_TRUE(fs && bs) << name << " has no Smoothable capability";
    BodyDriver d(30.0, Impairments{});
    Frame fr;
    fr.resize_for(d.layout());
    std::vector<FilterInput> in;
    while (d.read(fr)) {
      FilterInput x;
      x.dt = kDt;
      x.gyr = fr.imus[0].gyr;
      if (in.empty()) {
        StillPeriod p;
        p.acc = fr.imus[0].acc;
        p.mag = fr.imus[0].mag;
        p.gyr = Vec3::Zero();
        p.duration = 1.0;
        f->initialise(p);
      }
      in.push_back(x);
    }
    std::vector<Quat> qf;
    for (const FilterInput& x : in) qf.push_back(f->step(x).q);
    b->initialise(fs->reversed_start());
    ASSERT_TRUE(bs->continue_reversed(*f)) << name;
    double worst = 0.0;
    for (std::size_t i = in.size() - 1; i-- > 0;) {
      FilterInput x = in[i];
      x.gyr = -in[i].gyr;
      x.dt = in[i + 1].dt;
      worst = std::max(worst, angle_between(b->step(x).q, qf[i]));
    }
    EXPECT_LT(worst, tolerance) << name << ": the backward pass departs from the forward one by "
                                << worst << " rad";
  }
}

TEST_F(Smoothed, GapsADisturbanceAndAnOutOfRangeSampleGiveFiniteEstimatesEverywhere) {
  Impairments imp = noisy_biased();
  imp.gaps = imp.disturbance = imp.spike = true;
  for (const char* name : {"vqf", "model_ekf", "mekf"}) {
    const Track tr = run(name, EstimationMode::kOffline, imp, 40.0);
    ASSERT_EQ(tr.q.size(), 4000u) << name;
    for (std::size_t k = 0; k < tr.q.size(); ++k) {
      ASSERT_TRUE(tr.q[k].coeffs().allFinite()) << name << " at t = " << tr.t[k];
      ASSERT_NEAR(tr.q[k].norm(), 1.0, 1e-9) << name << " at t = " << tr.t[k];
    }
    EXPECT_GT(tr.summary.out_of_range_samples, 0u) << name;
  }
}

TEST_F(Smoothed, FilterWithoutTheCapabilityRunsCausalWithANote) {
  const Track causal = run("complementary", EstimationMode::kCausal, noisy_biased(), 20.0);
  const Track offline = run("complementary", EstimationMode::kOffline, noisy_biased(), 20.0);
  ASSERT_EQ(causal.q.size(), offline.q.size());
  for (std::size_t k = 0; k < causal.q.size(); ++k)
    ASSERT_EQ(causal.q[k].coeffs(), offline.q[k].coeffs()) << "at t = " << causal.t[k];
  ASSERT_EQ(offline.notes.size(), 1u);
  EXPECT_NE(offline.notes[0].find("'body'"), std::string::npos) << offline.notes[0];
  EXPECT_NE(offline.notes[0].find("causal"), std::string::npos) << offline.notes[0];
}

TEST(EstimationModeText, ParsesTheThreeModesAndRefusesOthers) {
  for (EstimationMode m :
       {EstimationMode::kCausal, EstimationMode::kOffline, EstimationMode::kFixedLag}) {
    EstimationMode back = EstimationMode::kCausal;
    ASSERT_TRUE(parse_estimation_mode(to_string(m), &back));
    EXPECT_EQ(back, m);
  }
  EstimationMode m = EstimationMode::kOffline;
  EXPECT_FALSE(parse_estimation_mode("smooth", &m));
  EXPECT_FALSE(parse_estimation_mode("", &m));
  EXPECT_EQ(m, EstimationMode::kOffline);
}

}  // namespace
}  // namespace kinfuse::core
