// Plugins for testing the conformance suite itself: a correct filter, switching policy and
// segment model (the suite must pass them), and `conformance_broken_filter`, a filter with three
// deliberate defects that the suite must name exactly:
//   - its quaternion is integrated as q + q_dot dt and never renormalised (quaternion stays unit);
//   - it appends to a growing history inside step() (no heap allocation in step);
//   - its parameter `gain` is declared without a unit (parameters declared with ...);
// and `conformance_shared_state_filter`, a correct filter except that its angular-acceleration
// estimate differentiates the gyroscope against a previous sample kept in a static shared by all
// instances (concurrent instances match sequential).
#include <cmath>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kinfuse::conformance_test {
namespace {

/// A gravity-aided gyro integrator (Mahony-style tilt correction), no magnetometer.
template <bool kBroken, bool kShared = false>
class TiltFilter final : public Filter {
 public:
  explicit TiltFilter(const Params& p) : gain_(p.get_double("gain")) {}

  static std::vector<ParamSpec> parameters() {
    return {param_double("gain", 1.0, kBroken ? "" : "1/s", 0.0, 100.0,
                         "tilt correction gain: rate of the accelerometer pull")};
  }

  void initialise(const StillPeriod& still) override {
    if (!all_finite(still.acc) || still.acc.norm() < 1e-6) {
      throw DataError("tilt filter: the still period has no finite accelerometer mean");
    }
    est_ = SegmentEstimate{};
    est_.q = still.q0 ? still.q0->normalized() : startup_orientation_gravity_only(still.acc);
    P_ = 0.01 * Mat3::Identity();
    history_.clear();
    previous_gyr() = Vec3::Zero();
    started_ = true;
  }

  const SegmentEstimate& step(const FilterInput& in) override {
    if (!started_) throw UsageError("tilt filter: step() before initialise()");
    est_.diagnostics.flags = FilterFlag::kMagMissing;
    if (!(in.dt > 0.0) || !std::isfinite(in.dt)) {
      est_.diagnostics.flags |= FilterFlag::kBadTimeStep;
      return est_;
    }
    Vec3 w = in.gyr;
    if (!all_finite(w)) {
      est_.diagnostics.flags |= FilterFlag::kGyrMissing;
      w = Vec3::Zero();
    }
    if (all_finite(in.acc) && in.acc.norm() > 1e-6) {
      const Vec3 up_pred = rotate_inverse(est_.q.normalized(), Vec3::UnitY());
      const Vec3 e = in.acc.normalized().cross(up_pred);
      w += gain_ * e;
      est_.diagnostics.innovation_norm = e.norm();
      est_.specific_force = in.acc;
    } else {
      est_.diagnostics.flags |= FilterFlag::kAccMissing;
    }
    if constexpr (kBroken) {
      // q <- q + q_dot dt, q_dot = 1/2 q [0, w], left off the unit sphere.
      const Quat q_dot(0.5 * (est_.q * Quat(0.0, w.x(), w.y(), w.z())).coeffs());
      est_.q.coeffs() += q_dot.coeffs() * in.dt;
      history_.push_back(est_.q.w());
    } else {
      const double angle = w.norm() * in.dt;
      if (angle > 0.0) {
        est_.q = (est_.q * Quat(Eigen::AngleAxisd(angle, w.normalized()))).normalized();
      }
    }
    est_.omega_dot = in.gyr.allFinite() ? Vec3((in.gyr - previous_gyr()) / in.dt) : Vec3::Zero();
    if (in.gyr.allFinite()) previous_gyr() = in.gyr;
    est_.omega = w;
    P_ = 0.99 * P_ + 1e-4 * in.dt * Mat3::Identity();
    est_.diagnostics.covariance_trace = P_.trace();
    return est_;
  }

  const SegmentEstimate& estimate() const override { return est_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), 3, 3);
  }
  Vec3 earth_field() const override { return Vec3::Constant(kMissing); }
  bool uses_magnetometer() const override { return false; }

 private:
  /// The previous gyroscope sample: the instance's own, or (the defect) one for all instances.
  Vec3& previous_gyr() {
    if constexpr (kShared) {
      static Vec3 shared = Vec3::Zero();  // trivially destructible; shared across instances
      return shared;
    } else {
      return previous_gyr_;
    }
  }

  double gain_;
  Vec3 previous_gyr_ = Vec3::Zero();
  SegmentEstimate est_;
  Mat3 P_ = Mat3::Identity();
  std::vector<double> history_;
  bool started_ = false;
};

/// Keeps the root on a loaded foot; switches only when the root foot unloads.
class HoldPolicy final : public SwitchingPolicy {
 public:
  explicit HoldPolicy(const Params& p) : fraction_(p.get_double("threshold_fraction")) {}

  static std::vector<ParamSpec> parameters() {
    return {param_double("threshold_fraction", 0.2, "1", 0.01, 0.9,
                         "load above which a foot counts as loaded, fraction of body weight")};
  }

  void configure(const std::vector<std::string>& candidates, double body_weight_n) override {
    if (candidates.empty()) throw ParameterError("candidates", "hold policy: no root candidate");
    count_ = static_cast<int>(candidates.size());
    weight_ = body_weight_n;
    largest_ = 0.0;
    root_ = 0;
  }

  RootDecision update(double, std::span<const double> loads) override {
    double total = 0.0;
    for (double f : loads) total += std::isfinite(f) ? f : 0.0;
    largest_ = std::max(largest_, total);
    const double weight = std::isfinite(weight_) ? weight_ : largest_;
    const double threshold = fraction_ * weight;
    auto loaded = [&](int i) {
      const double f = loads[static_cast<std::size_t>(i)];
      return std::isfinite(f) && f > threshold && f > 0.0;
    };
    RootDecision d;
    const int before = root_;
    if (!loaded(root_)) {
      int found = -1;
      for (int i = 0; i < count_ && found < 0; ++i) {
        if (loaded(i)) found = i;
      }
      if (found >= 0) root_ = found;
      d.no_load = found < 0;
    }
    d.root = root_;
    d.switched = root_ != before;
    return d;
  }

 private:
  double fraction_;
  int count_ = 1;
  double weight_ = kMissing;
  double largest_ = 0.0;
  int root_ = 0;
};

/// A rigid segment with named points and an optional fixed contact point.
class PointsModel final : public SegmentModel {
 public:
  explicit PointsModel(const Params& p)
      : q_si_(p.get_quat("q_si")),
        points_(p.get_vec3_map("points")),
        contact_(p.get_vec3("contact")),
        has_contact_(p.get_bool("has_contact")) {}

  static std::vector<ParamSpec> parameters() {
    return {param_quat("q_si", Quat::Identity(), "IMU to segment rotation, w x y z"),
            param_vec3_map("points", Vec3Map{}, "m", "IMU to each joint centre, segment frame"),
            param_vec3("contact", Vec3(0.0, -0.08, 0.0), "m",
                       "IMU to the ground contact point without insole data, segment frame"),
            param_bool("has_contact", true, "whether the segment may be the root")};
  }

  Quat imu_to_segment() const override { return q_si_; }
  std::size_t point_count() const override { return points_.size(); }
  std::string_view point_name(std::size_t i) const override { return points_[i].first; }
  Vec3 point(std::size_t i) const override { return points_[i].second; }
  bool has_contact() const override { return has_contact_; }
  Vec3 contact_lever_arm(const InsoleSample* insole) const override {
    Vec3 c = contact_;
    if (insole != nullptr && all_finite(insole->cop)) c += insole->cop;
    return -c;  // contact point -> IMU
  }

 private:
  Quat q_si_;
  Vec3Map points_;
  Vec3 contact_;
  bool has_contact_;
};

using GoodFilter = TiltFilter<false>;
using BrokenFilter = TiltFilter<true>;
using SharedStateFilter = TiltFilter<false, true>;

}  // namespace
}  // namespace kinfuse::conformance_test

#if defined(KINFUSE_CONFORMANCE_TEST_SHARED_STATE)
KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::SharedStateFilter,
                                            "conformance_shared_state_filter", kFilter, "1.0.0",
                                            "Filter with state shared across instances (tests)"));
#elif defined(KINFUSE_CONFORMANCE_TEST_BROKEN)
KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::BrokenFilter,
                                            "conformance_broken_filter", kFilter, "1.0.0",
                                            "Deliberately broken filter (conformance tests)"));
#else
KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::GoodFilter, "conformance_good_filter", kFilter,
                         "1.0.0", "Correct tilt filter (conformance tests)"),
    KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::HoldPolicy, "conformance_good_policy",
                         kSwitchingPolicy, "1.0.0", "Correct hold policy (conformance tests)"),
    KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::PointsModel, "conformance_good_model",
                         kSegmentModel, "1.0.0", "Correct rigid model (conformance tests)"));
#endif
