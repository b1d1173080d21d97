// Test-only plugins for the chain tests (built into the test's own plugin directory, never
// installed):
//  * `test_oracle` (Filter): returns the true state of the analytic motion (analytic_motion.hpp)
//    for its segment; the specific force it hands on is the accelerometer sample it was given.
//  * `test_rigid` (SegmentModel): q_si, named points, and optionally one point that is a fixed
//    ground contact (the root's contact lever arm is then the vector from it to the IMU).
//  * `test_root` (SwitchingPolicy): a fixed root by name, switching to `then_root` at `switch_at`.
#include <cmath>
#include <limits>

#include "analytic_motion.hpp"
#include "kinfuse/filter.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kinfuse::test {
namespace {

class OracleFilter final : public Filter {
 public:
  explicit OracleFilter(const Params& p)
      : motion_(chain_motion(static_cast<int>(p.get_int("chain_segments")))),
        segment_(static_cast<std::size_t>(p.get_int("segment"))),
        t0_(p.get_double("t0")) {}
  static std::vector<ParamSpec> parameters() {
    return {param_int("chain_segments", 2, 1, 3, "segments of the analytic chain"),
            param_int("segment", 0, 0, 2, "which segment of it this filter is"),
            param_double("t0", 0.0, "s", -1e9, 1e9, "time of the start-up state")};
  }
  void initialise(const StillPeriod&) override {
    t_ = t0_;
    fill();
    initialised_ = true;
  }
  const SegmentEstimate& step(const FilterInput& in) override {
    if (!initialised_) throw UsageError("test_oracle: step before initialise");
    t_ += in.dt;
    fill();
    est_.specific_force = in.acc;
    return est_;
  }
  const SegmentEstimate& estimate() const override { return est_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(p_.data(), 1, 1);
  }
  Vec3 earth_field() const override { return Vec3::Constant(kMissing); }
  bool uses_magnetometer() const override { return false; }

 private:
  void fill() {
    const SegmentMotion& s = motion_[segment_];
    est_.q = orientation(s, t_);
    est_.omega = omega(s, t_);
    est_.omega_dot = omega_dot(s, t_);
    est_.specific_force = specific_force(motion_, segment_, t_);
  }
  std::vector<SegmentMotion> motion_;
  std::size_t segment_;
  double t0_, t_ = 0.0;
  bool initialised_ = false;
  SegmentEstimate est_;
  Eigen::Matrix<double, 1, 1> p_ = Eigen::Matrix<double, 1, 1>::Zero();
};

class TestRigid final : public SegmentModel {
 public:
  explicit TestRigid(const Params& p)
      : q_si_(p.get_quat("q_si")), points_(p.get_vec3_map("points")) {
    const std::string& c = p.get_string("contact");
    contact_ = c.empty() ? PointId::none() : find_point(c);
    if (!c.empty() && !contact_.is_point()) {
      throw ParameterError("contact", "test_rigid: no point " + c);
    }
  }
  static std::vector<ParamSpec> parameters() {
    return {param_quat("q_si", Quat::Identity(), "IMU -> segment"),
            param_vec3_map("points", std::nullopt, "m", "IMU -> named points, segment frame"),
            param_string("contact", "", {}, "point that is a fixed ground contact (root)")};
  }
  Quat imu_to_segment() const override { return q_si_; }
  std::size_t point_count() const override { return points_.size(); }
  std::string_view point_name(std::size_t i) const override { return points_[i].first; }
  Vec3 point(std::size_t i) const override { return points_[i].second; }
  bool has_contact() const override { return contact_.is_point(); }
  Vec3 contact_lever_arm(const InsoleSample*) const override {
    return -points_[contact_.index()].second;
  }

 private:
  Quat q_si_;
  Vec3Map points_;
  PointId contact_;
};

class TestRoot final : public SwitchingPolicy {
 public:
  explicit TestRoot(const Params& p)
      : root_name_(p.get_string("root")),
        then_name_(p.get_string("then_root")),
        switch_at_(p.get_double("switch_at")),
        force_(p.get_bool("force")),
        force_root_(static_cast<int>(p.get_int("force_root"))) {}
  static std::vector<ParamSpec> parameters() {
    return {param_string("root", "", {}, "root segment (empty: the first candidate)"),
            param_string("then_root", "", {}, "root after switch_at (empty: no switch)"),
            param_double("switch_at", std::numeric_limits<double>::infinity(), "s", -1e300,
                         std::numeric_limits<double>::infinity(), "time of the switch"),
            param_bool("force", false, "return force_root as the root, whatever it is"),
            param_int("force_root", 0, -100, 100, "the root index returned when force is set")};
  }
  void configure(const std::vector<std::string>& candidates, double) override {
    root_ = index(candidates, root_name_, "root");
    then_ = then_name_.empty() ? root_ : index(candidates, then_name_, "then_root");
  }
  RootDecision update(double t, std::span<const double>) override {
    const int r = force_ ? force_root_ : t >= switch_at_ ? then_ : root_;
    RootDecision d;
    d.root = r;
    d.switched = last_ >= 0 && r != last_;
    last_ = r;
    return d;
  }

 private:
  static int index(const std::vector<std::string>& c, const std::string& name, const char* key) {
    if (name.empty()) return 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c[i] == name) return static_cast<int>(i);
    }
    throw ParameterError(key, "test_root: '" + name + "' is not a root candidate");
  }
  std::string root_name_, then_name_;
  double switch_at_;
  bool force_;
  int force_root_;
  int root_ = 0, then_ = 0, last_ = -1;
};

}  // namespace
}  // namespace kinfuse::test

KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(kinfuse::test::OracleFilter, "test_oracle", kFilter, "1.0.0",
                         "chain tests: the true state of an analytic motion"),
    KINFUSE_PLUGIN_CLASS(kinfuse::test::TestRigid, "test_rigid", kSegmentModel, "1.0.0",
                         "chain tests: rigid segment with an optional fixed contact point"),
    KINFUSE_PLUGIN_CLASS(kinfuse::test::TestRoot, "test_root", kSwitchingPolicy, "1.0.0",
                         "chain tests: a fixed root, optionally switched once"))
