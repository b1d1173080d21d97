// example_csv: a SensorDriver for a simple third-party CSV layout, the worked example of the
// kinfuse plugin kit (see ../README.md).
//
// The layout, one IMU per file:
//   time_ms,ax,ay,az,gx,gy,gz[,qw,qx,qy,qz]
//   0,0.002,1.001,-0.004,0.12,-0.30,0.05
//   ...
// time in milliseconds (strictly increasing), specific force in g, angular rate in deg/s, all in
// the IMU's own frame. No magnetometer. An empty field is a missing value. The driver converts to
// the kinfuse units (s, m/s^2, rad/s) and names its single IMU source after the parameter
// `source` (default "imu").
//
// The optional columns qw,qx,qy,qz are an optical reference: the unit quaternion (scalar first)
// from the IMU frame to the optical system's world frame. The driver exposes them as the
// reference-orientation source of the same name as the IMU source (the in-tree csv driver's
// `<source>_ref_q{w,x,y,z}`), which is where `kinfuse compare` looks for a single-IMU
// recording's reference. A row with any of the four empty has no reference (valid = false).
#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>

#include "kinfuse/errors.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/sensor_driver.hpp"

namespace example_csv {
namespace {

constexpr std::string_view kHeader = "time_ms,ax,ay,az,gx,gy,gz";
constexpr std::string_view kReferenceColumns = ",qw,qx,qy,qz";
constexpr int kImuFields = 7;
constexpr int kMaxFields = kImuFields + 4;
constexpr double kMaxNormError = 0.01;  // a reference quaternion further from unit is refused
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

/// Parses one field: a number, or empty for a missing value. False if it is neither.
bool parse_field(std::string_view text, double* out) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\r')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\r')) text.remove_suffix(1);
  if (text.empty()) {
    *out = kinfuse::kMissing;
    return true;
  }
  if (text.front() == '+') text.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), *out);
  return ec == std::errc() && ptr == text.data() + text.size() && std::isfinite(*out);
}

class ExampleCsvDriver final : public kinfuse::SensorDriver {
 public:
  explicit ExampleCsvDriver(const kinfuse::Params& p)
      : g_(p.get_double("g")), source_(p.get_string("source")) {}

  static std::vector<kinfuse::ParamSpec> parameters() {
    return {kinfuse::param_double("g", 9.80665, "m/s^2", 9.7, 9.9,
                                  "value of 1 g used to convert the accelerometer to m/s^2"),
            kinfuse::param_string("source", "imu", {},
                                  "name of the IMU source in the recording layout")};
  }

  void open(const std::string& location) override {
    path_ = location;
    in_.close();
    in_.clear();
    in_.open(location);
    if (!in_) throw kinfuse::DataError(location + ": cannot open the file");
    line_number_ = 1;
    if (!std::getline(in_, line_)) throw kinfuse::DataError(location + ":1: empty file");
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    const std::string with_reference = std::string(kHeader) + std::string(kReferenceColumns);
    if (line_ != kHeader && line_ != with_reference) {
      throw kinfuse::DataError(location + ":1: expected the header '" + std::string(kHeader) +
                               "' or '" + with_reference + "', got '" + line_ + "'");
    }
    has_reference_ = line_ == with_reference;
    fields_ = has_reference_ ? kMaxFields : kImuFields;
    layout_ = kinfuse::RecordingLayout{};
    layout_.imu_sources = {source_};
    if (has_reference_) layout_.reference_quats = {source_};
    previous_t_ = -INFINITY;
    opened_ = true;
  }

  const kinfuse::RecordingLayout& layout() const override { return layout_; }

  bool read(kinfuse::Frame& frame) override {
    if (!opened_) throw kinfuse::UsageError("example_csv: read() before open()");
    for (;;) {
      if (!std::getline(in_, line_)) return false;
      ++line_number_;
      if (line_.find_first_not_of(" \r") != std::string::npos) break;  // skip blank lines
    }
    double v[kMaxFields];
    std::string_view rest = line_;
    for (int i = 0; i < fields_; ++i) {
      const std::size_t comma = rest.find(',');
      if ((comma == std::string_view::npos) != (i == fields_ - 1)) {
        fail("expected " + std::to_string(fields_) + " comma-separated fields");
      }
      if (!parse_field(rest.substr(0, comma), &v[i])) {
        fail("field " + std::to_string(i + 1) + " is not a number");
      }
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    const double t = v[0] / 1000.0;  // ms -> s
    if (!std::isfinite(t) || !(t > previous_t_)) fail("time_ms does not increase");
    previous_t_ = t;
    frame.t = t;
    kinfuse::ImuSample& imu = frame.imus.at(0);
    imu.acc = kinfuse::Vec3(v[1], v[2], v[3]) * g_;         // g -> m/s^2
    imu.gyr = kinfuse::Vec3(v[4], v[5], v[6]) * kDegToRad;  // deg/s -> rad/s
    imu.mag = kinfuse::Vec3::Constant(kinfuse::kMissing);
    imu.fresh = true;
    if (has_reference_) {
      kinfuse::ReferenceOrientation& ref = frame.reference_quats.at(0);
      const kinfuse::Quat q(v[7], v[8], v[9], v[10]);  // w x y z
      ref.valid = q.coeffs().allFinite();
      if (ref.valid) {
        const double norm = q.norm();
        if (std::abs(norm - 1.0) > kMaxNormError) {
          fail("the reference quaternion qw,qx,qy,qz has norm " + std::to_string(norm) + ", not 1");
        }
        ref.q = q.normalized();
      } else {
        ref.q = kinfuse::Quat::Identity();
      }
    }
    return true;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw kinfuse::DataError(path_ + ":" + std::to_string(line_number_) + ": " + why);
  }

  double g_;
  std::string source_;
  std::string path_;
  std::ifstream in_;
  std::string line_;
  long line_number_ = 0;
  double previous_t_ = -INFINITY;
  bool opened_ = false;
  bool has_reference_ = false;  // the header has the qw,qx,qy,qz columns
  int fields_ = kImuFields;     // fields per row
  kinfuse::RecordingLayout layout_;
};

}  // namespace
}  // namespace example_csv

KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(example_csv::ExampleCsvDriver, "example_csv", kSensorDriver, "1.0.0",
                         "time_ms,ax,ay,az,gx,gy,gz[,qw,qx,qy,qz] CSV (g, deg/s), one IMU"));
