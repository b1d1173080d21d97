// Plugin `gyro_integration`: strapdown integration of the gyroscope from the start-up orientation
// (eq 13), q <- q ⊗ exp(w dt) with the exact quaternion exponential and w the mean of the two
// samples bounding the step (minus the still-period mean when use_startup_bias). No accelerometer
// or magnetometer correction: the baseline that shows the drift the other filters remove.
// covariance(): 3x3 attitude error (rad^2, segment frame), growing by (gyro_noise dt)^2 per step.
#pragma once

#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse_filters/common.hpp"

namespace kinfuse::filters {

/// Gyroscope-only strapdown integration (see the file comment).
class GyroIntegration final : public Filter {
 public:
  /// Builds from validated parameters (see parameters()).
  explicit GyroIntegration(const Params& params);
  /// The parameter declaration.
  static std::vector<ParamSpec> parameters();

  void initialise(const StillPeriod& still) override;
  const SegmentEstimate& step(const FilterInput& in) override;
  const SegmentEstimate& estimate() const override { return estimate_; }
  Eigen::Map<const Eigen::MatrixXd> covariance() const override {
    return Eigen::Map<const Eigen::MatrixXd>(P_.data(), 3, 3);
  }
  Vec3 earth_field() const override { return field_earth_; }
  bool uses_magnetometer() const override { return false; }

 private:
  double gyro_noise_;
  bool use_mag_startup_, use_startup_bias_;
  bool initialised_ = false;
  Quat q_ = Quat::Identity();
  Mat3 P_ = Mat3::Zero();
  Vec3 startup_bias_ = Vec3::Zero();
  Vec3 field_earth_{kMissing, kMissing, kMissing};
  Vec3 last_gyr_ = Vec3::Zero();
  bool have_last_gyr_ = false;
  RateDifferentiator differentiator_;
  SegmentEstimate estimate_;
};

}  // namespace kinfuse::filters
