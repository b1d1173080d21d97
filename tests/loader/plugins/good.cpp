// The well-formed test plugin library: one small but real class of each of the four kinds.
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "fixed_root.hpp"
#include "kinfuse/filter.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/sensor_driver.hpp"

namespace kft {
namespace {

using kinfuse::Params;
using kinfuse::ParamSpec;
using kinfuse::Quat;
using kinfuse::Vec3;

/// Integrates the gyroscope only: q <- q * exp(scale * omega * dt / 2). The "covariance" is the
/// integrated time times the identity (a random-walk stand-in), 3x3.
class GyroFilter : public kinfuse::Filter {
 public:
  explicit GyroFilter(const Params& params) : scale_(params.get_double("gyro_scale")) {}

  static std::vector<ParamSpec> parameters() {
    return {kinfuse::param_double("gyro_scale", 1.0, "", 0.0, 10.0,
                                  "factor applied to the angular rate before integration")};
  }

  void initialise(const kinfuse::StillPeriod& still) override {
    if (!still.acc.allFinite()) {
      throw kinfuse::DataError("kft_gyro_filter: the still period has no accelerometer mean");
    }
    estimate_ = kinfuse::SegmentEstimate{};
    estimate_.q = still.q0.value_or(Quat::Identity());
    elapsed_ = 0.0;
    initialised_ = true;
    update_covariance();
  }

  const kinfuse::SegmentEstimate& step(const kinfuse::FilterInput& in) override {
    if (!initialised_) throw kinfuse::UsageError("kft_gyro_filter: step() before initialise()");
    estimate_.diagnostics.flags = {};
    if (!(in.dt > 0.0) || !std::isfinite(in.dt)) {
      estimate_.diagnostics.flags |= kinfuse::FilterFlag::kBadTimeStep;
      return estimate_;
    }
    if (!in.gyr.allFinite()) {
      estimate_.diagnostics.flags |= kinfuse::FilterFlag::kGyrMissing;
      return estimate_;
    }
    const Vec3 rotation = scale_ * in.gyr * in.dt;
    const double angle = rotation.norm();
    if (angle > 0.0) {
      estimate_.q = (estimate_.q * Quat(Eigen::AngleAxisd(angle, rotation / angle))).normalized();
    }
    estimate_.omega = in.gyr;
    elapsed_ += in.dt;
    update_covariance();
    return estimate_;
  }

  const kinfuse::SegmentEstimate& estimate() const override { return estimate_; }

  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(covariance_.data(), 3, 3);
  }

  Vec3 earth_field() const override { return Vec3::Constant(kinfuse::kMissing); }
  bool uses_magnetometer() const override { return false; }

 private:
  void update_covariance() {
    covariance_.fill(0.0);
    for (int i = 0; i < 3; ++i) covariance_[static_cast<std::size_t>(4 * i)] = elapsed_;
    estimate_.diagnostics.covariance_trace = 3.0 * elapsed_;
  }

  double scale_;
  kinfuse::SegmentEstimate estimate_;
  std::array<double, 9> covariance_{};
  double elapsed_ = 0.0;
  bool initialised_ = false;
};

/// A rigid segment with the IMU mounting q_si and named points from the parameters.
class PointSegment : public kinfuse::SegmentModel {
 public:
  explicit PointSegment(const Params& params)
      : q_si_(params.get_quat("q_si")), points_(params.get_vec3_map("points")) {}

  static std::vector<ParamSpec> parameters() {
    return {kinfuse::param_quat("q_si", Quat::Identity(), "IMU frame to segment frame, w x y z"),
            kinfuse::param_required("points", kinfuse::ParamType::kVec3Map, "m",
                                    "IMU to each named point, segment frame")};
  }

  Quat imu_to_segment() const override { return q_si_; }
  std::size_t point_count() const override { return points_.size(); }
  std::string_view point_name(std::size_t i) const override { return points_[i].first; }
  Vec3 point(std::size_t i) const override { return points_[i].second; }
  bool has_contact() const override { return false; }
  Vec3 contact_lever_arm(const kinfuse::InsoleSample*) const override { return Vec3::Zero(); }

 private:
  Quat q_si_;
  kinfuse::Vec3Map points_;
};

/// A generator: `frames` samples at `rate_hz` of one IMU "imu" turning at constant `gyr`, at
/// rest otherwise (specific force +9.81 up).
class ConstantRateDriver : public kinfuse::SensorDriver {
 public:
  explicit ConstantRateDriver(const Params& params)
      : frames_(params.get_int("frames")),
        rate_hz_(params.get_double("rate_hz")),
        gyr_(params.get_vec3("gyr")) {
    layout_.imu_sources = {"imu"};
  }

  static std::vector<ParamSpec> parameters() {
    return {kinfuse::param_int("frames", 100, 1, 1e6, "number of frames to generate"),
            kinfuse::param_double("rate_hz", 100.0, "Hz", 1.0, 10000.0, "sample rate"),
            kinfuse::param_vec3("gyr", Vec3::Zero(), "rad/s", "constant angular rate, IMU frame")};
  }

  void open(const std::string& /*location*/) override { next_ = 0; }
  const kinfuse::RecordingLayout& layout() const override { return layout_; }

  bool read(kinfuse::Frame& frame) override {
    if (next_ >= frames_) return false;
    frame.t = static_cast<double>(next_) / rate_hz_;
    frame.imus[0].gyr = gyr_;
    frame.imus[0].acc = Vec3(0.0, kinfuse::kGravity, 0.0);
    frame.imus[0].fresh = true;
    ++next_;
    return true;
  }

 private:
  std::int64_t frames_;
  double rate_hz_;
  Vec3 gyr_;
  std::int64_t next_ = 0;
  kinfuse::RecordingLayout layout_;
};

}  // namespace
}  // namespace kft

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kft::GyroFilter, "kft_gyro_filter", kFilter, "1.2.0",
                                            "test: integrates the gyroscope only"),
                       KINFUSE_PLUGIN_CLASS(kft::PointSegment, "kft_point_segment", kSegmentModel,
                                            "1.0.0", "test: rigid segment with named points"),
                       KINFUSE_PLUGIN_CLASS(kft::ConstantRateDriver, "kft_constant_rate",
                                            kSensorDriver, "1.0.0",
                                            "test: one IMU turning at a constant rate"),
                       KINFUSE_PLUGIN_CLASS(kft::FixedRoot, "kft_fixed_root", kSwitchingPolicy,
                                            "0.3.1",
                                            "test: always the same root \"quoted\", with a comma"));
