// Sensor drivers for testing the conformance suite itself. Each generates the same 4 s recording
// of one IMU turning about all three axes, with an optical-style reference orientation of the
// same source (mounted at a constant rotation from the IMU), at 100 Hz. The location it opens is
// any text starting with "generated:" (its own sample_location() is "generated:walk"), so it also
// stands for a file driver that declares its own sample.
//
// KINFUSE_TEST_DRIVER_DEFECT selects one deliberate defect, which the suite must name exactly:
//   0  none (`conformance_good_driver`): every check passes;
//   1  read() allocates a scratch buffer on every frame (`conformance_allocating_driver`:
//      no heap allocation in read);
//   2  the reference quaternion is stored in x y z w order, as a reader that copies the columns
//      w x y z into Eigen's coeffs() would (`conformance_xyzw_driver`: reference quaternions
//      follow gyroscope);
//   3  recording_description() is not valid YAML (`conformance_bad_description_driver`:
//      recording description is valid yaml).
#include <cmath>
#include <string>
#include <vector>

#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/sensor_driver.hpp"

#ifndef KINFUSE_TEST_DRIVER_DEFECT
#error "KINFUSE_TEST_DRIVER_DEFECT must be defined (0-3)"
#endif

namespace kinfuse::conformance_test {
namespace {

constexpr int kDefect = KINFUSE_TEST_DRIVER_DEFECT;
constexpr double kRate = 100.0;  // Hz
constexpr const char* kPrefix = "generated:";

/// Body rate of the generated motion at time t, IMU frame, rad/s.
Vec3 body_rate(double t) {
  return Vec3(1.5 * std::sin(1.1 * t), 1.2 * std::sin(0.7 * t + 1.0), 1.8 * std::cos(0.9 * t));
}

class GeneratedDriver final : public SensorDriver {
 public:
  explicit GeneratedDriver(const Params& p) : seconds_(p.get_double("seconds")) {}

  static std::vector<ParamSpec> parameters() {
    return {param_double("seconds", 4.0, "s", 0.5, 60.0, "length of the generated recording")};
  }

  void open(const std::string& location) override {
    if (location.rfind(kPrefix, 0) != 0) {
      throw DataError("test driver: cannot open '" + location + "' (it reads only '" + kPrefix +
                      "...' locations, e.g. its sample '" + sample_location() + "')");
    }
    layout_ = RecordingLayout{};
    layout_.imu_sources = {"imu"};
    layout_.reference_quats = {"imu"};
    count_ = static_cast<long>(seconds_ * kRate) + 1;
    k_ = 0;
    q_ = Quat(Eigen::AngleAxisd(0.3, Vec3(1.0, 0.0, 1.0).normalized()));
    open_ = true;
  }

  const RecordingLayout& layout() const override { return layout_; }

  bool read(Frame& frame) override {
    if (!open_ || k_ >= count_ || frame.imus.empty() || frame.reference_quats.empty()) {
      return false;
    }
    const double dt = 1.0 / kRate;
    const double t = static_cast<double>(k_) * dt;
    if (k_ > 0) {  // q(t) from q(t - dt) through the rate at the interval's midpoint
      const Vec3 w = body_rate(t - 0.5 * dt);
      q_ = (q_ * Quat(Eigen::AngleAxisd(w.norm() * dt, w.normalized()))).normalized();
    }
    frame.t = t;
    ImuSample& imu = frame.imus[0];
    imu.gyr = body_rate(t);
    imu.acc = rotate_inverse(q_, Vec3(0.0, kGravity, 0.0));  // specific force, no translation
    imu.mag = rotate_inverse(q_, Vec3(20.0, -40.0, 5.0));
    imu.fresh = true;
    // The reference describes a marker frame mounted at a constant rotation from the IMU.
    const Quat q_ref = (q_ * mounting_).normalized();
    ReferenceOrientation& ref = frame.reference_quats[0];
    ref.valid = true;
    if constexpr (kDefect == 2) {
      // The columns w x y z copied into Eigen's storage order x y z w.
      ref.q.coeffs() << q_ref.w(), q_ref.x(), q_ref.y(), q_ref.z();
    } else {
      ref.q = q_ref;
    }
    if constexpr (kDefect == 1) {
      std::vector<double> scratch(64, t);  // a fresh buffer on every frame
      frame.t = scratch.back();
    }
    ++k_;
    return true;
  }

  std::string recording_description() const override {
    if constexpr (kDefect == 3) {
      return "recording:\n  sources: [imu, other\n  body: {imu: imu}\n";  // unclosed list
    } else {
      return "recording:\n  name: generated\n  segments:\n    body: {imu: imu}\n";
    }
  }

  std::string sample_location() const override { return "generated:walk"; }

 private:
  double seconds_;
  RecordingLayout layout_;
  long count_ = 0;
  long k_ = 0;
  bool open_ = false;
  Quat q_ = Quat::Identity();
  Quat mounting_ = Quat(Eigen::AngleAxisd(0.7, Vec3(0.2, -1.0, 0.4).normalized()));
};

}  // namespace
}  // namespace kinfuse::conformance_test

#if KINFUSE_TEST_DRIVER_DEFECT == 0
#define KINFUSE_TEST_DRIVER_NAME "conformance_good_driver"
#elif KINFUSE_TEST_DRIVER_DEFECT == 1
#define KINFUSE_TEST_DRIVER_NAME "conformance_allocating_driver"
#elif KINFUSE_TEST_DRIVER_DEFECT == 2
#define KINFUSE_TEST_DRIVER_NAME "conformance_xyzw_driver"
#else
#define KINFUSE_TEST_DRIVER_NAME "conformance_bad_description_driver"
#endif

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kinfuse::conformance_test::GeneratedDriver,
                                            KINFUSE_TEST_DRIVER_NAME, kSensorDriver, "1.0.0",
                                            "Generated one-IMU recording (conformance tests)"));
