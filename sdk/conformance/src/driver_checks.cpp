// Conformance checks of the SensorDriver kind (sensor_driver.hpp): timestamps, SI units, end of
// stream, no allocation in read(), reference quaternions consistent with the gyroscopes, a
// well-formed recording description, errors naming the source.
#include <yaml-cpp/yaml.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "common.hpp"

namespace kinfuse::conformance {
namespace {

using internal::catch_all;
using internal::Caught;
using internal::describe;

/// Frames read beyond this count mean the stream does not end.
constexpr std::size_t kMaxFrames = 2'000'000;

std::shared_ptr<SensorDriver> make(const Subject<SensorDriver>& s) {
  return s.factory(internal::check_params(s.manifest, s.parameters, s.base_params));
}

/// "the good sample 'data/x.csv'" or "the generator (no location)".
std::string source_text(const std::string& location) {
  return location.empty() ? std::string("the source with an empty location")
                          : "source '" + location + "'";
}

/// The well-formed source the checks read: the one given (Subject::good_location, `--good
/// FILE`), else the driver's own sample (SensorDriver::sample_location()), else the empty
/// location if the driver opens it (a generator). `usable` is false when there is none; `hint`
/// then says how to give one.
struct GoodSource {
  bool usable = false;
  std::string location;
  std::string hint;
};

GoodSource good_source(const Subject<SensorDriver>& s) {
  GoodSource g;
  if (!s.good_location.empty()) {
    g.usable = true;
    g.location = s.good_location;
    return g;
  }
  std::shared_ptr<SensorDriver> d;
  const Caught made = catch_all([&] { d = make(s); });
  if (made.outcome != Caught::Outcome::kReturned || !d) {
    g.hint = "the driver could not be created with the checks' parameters: " + describe(made);
    return g;
  }
  const std::string sample = d->sample_location();
  if (!sample.empty()) {
    g.usable = true;
    g.location = sample;
    return g;
  }
  const Caught c = catch_all([&] { d->open(std::string()); });
  if (c.outcome == Caught::Outcome::kReturned) {
    g.usable = true;  // a generator: the empty location is its source
    return g;
  }
  g.hint =
      "needs a well-formed sample source, and the driver declares none "
      "(sample_location() is empty) and cannot open an empty location: give one with "
      "`kinfuse conformance ... --good FILE` (Subject::good_location in-process)";
  return g;
}

/// Skips the running check (returning from it) when there is no good source.
#define KINFUSE_REQUIRE_GOOD_SOURCE(s, g) \
  const GoodSource g = good_source(s);    \
  if (!g.usable) GTEST_SKIP() << g.hint

/// Opens the good source `location`; fails the check (returning null) if that throws.
std::shared_ptr<SensorDriver> open_good(const Subject<SensorDriver>& s, const std::string& location,
                                        Frame* frame) {
  auto d = make(s);
  const Caught c = catch_all([&] { d->open(location); });
  if (c.outcome != Caught::Outcome::kReturned) {
    ADD_FAILURE() << "opening " << source_text(location) << " " << describe(c);
    return nullptr;
  }
  frame->resize_for(d->layout());
  return d;
}

/// Reads every frame of the good source, calling `on_frame` on each; false after a failure.
template <class F>
bool read_all(const Subject<SensorDriver>& s, const std::string& location, F&& on_frame,
              std::size_t* count) {
  Frame frame;
  auto d = open_good(s, location, &frame);
  if (!d) return false;
  *count = 0;
  for (;;) {
    bool more = false;
    const Caught c = catch_all([&] { more = d->read(frame); });
    if (c.outcome != Caught::Outcome::kReturned) {
      ADD_FAILURE() << "reading frame " << *count << " of " << source_text(location) << " "
                    << describe(c);
      return false;
    }
    if (!more) break;
    if (++*count > kMaxFrames) {
      ADD_FAILURE() << "more than " << kMaxFrames << " frames: the stream does not end";
      return false;
    }
    on_frame(*d, frame);
  }
  return true;
}

void check_timestamps(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  double previous = -INFINITY;
  std::size_t bad = 0;
  std::string first_bad;
  std::size_t index = 0;
  std::size_t n = 0;
  const bool ok = read_all(
      s, good.location,
      [&](const SensorDriver&, const Frame& f) {
        if (!std::isfinite(f.t) || !(f.t > previous)) {
          if (bad++ == 0) {
            first_bad = "frame " + std::to_string(index) + ": t = " + std::to_string(f.t) +
                        " after " + std::to_string(previous);
          }
        }
        previous = f.t;
        ++index;
      },
      &n);
  if (!ok) return;
  EXPECT_GT(n, 0u) << source_text(good.location) << " gave no frame at all";
  EXPECT_EQ(bad, 0u) << bad << " timestamps do not strictly increase; first at " << first_bad;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void check_units(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  std::vector<std::vector<double>> acc;
  std::vector<std::vector<double>> gyr;
  std::vector<double> dts;
  double max_force = -INFINITY;
  double min_force = INFINITY;
  double max_cop = 0.0;
  double worst_quat = 0.0;
  double max_angle = 0.0;
  std::vector<std::string> imu_names;  // a copy: the driver is gone after read_all()
  bool any_frame = false;
  double previous = NAN;
  std::size_t n = 0;
  const bool ok = read_all(
      s, good.location,
      [&](const SensorDriver& d, const Frame& f) {
        if (!any_frame) imu_names = d.layout().imu_sources;
        any_frame = true;
        acc.resize(f.imus.size());
        gyr.resize(f.imus.size());
        if (std::isfinite(previous)) dts.push_back(f.t - previous);
        previous = f.t;
        for (std::size_t i = 0; i < f.imus.size(); ++i) {
          if (f.imus[i].acc.allFinite()) acc[i].push_back(f.imus[i].acc.norm());
          if (f.imus[i].gyr.allFinite()) gyr[i].push_back(f.imus[i].gyr.norm());
        }
        for (const InsoleSample& ins : f.insoles) {
          if (std::isfinite(ins.force)) {
            max_force = std::max(max_force, ins.force);
            min_force = std::min(min_force, ins.force);
          }
          if (ins.cop.allFinite()) max_cop = std::max(max_cop, ins.cop.norm());
        }
        for (const ReferenceOrientation& r : f.reference_quats) {
          if (r.valid) worst_quat = std::max(worst_quat, std::abs(r.q.norm() - 1.0));
        }
        for (std::size_t i = 0; i < f.reference_scalars.size(); ++i) {
          const std::string& name = d.layout().reference_scalars[i];
          const double v = f.reference_scalars[i];
          if (name.find("angle") != std::string::npos && std::isfinite(v)) {
            max_angle = std::max(max_angle, std::abs(v));
          }
        }
      },
      &n);
  if (!ok || !any_frame) {
    if (ok) ADD_FAILURE() << source_text(good.location) << " gave no frame at all";
    return;
  }
  if (!dts.empty()) {
    const double dt = median(dts);
    EXPECT_TRUE(dt > 1e-5 && dt < 1.0)
        << "the median time step is " << dt << ": timestamps are not in seconds";
  }
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const std::string name = i < imu_names.size() ? imu_names[i] : std::to_string(i);
    if (!acc[i].empty()) {
      const double m = median(acc[i]);
      EXPECT_TRUE(m > 6.0 && m < 14.0) << "IMU '" << name << "': median |acc| is " << m
                                       << ", not about 9.81 m/s^2 (in g? in mm/s^2?)";
    }
    if (!gyr[i].empty()) {
      const double m = median(gyr[i]);
      const double mx = *std::max_element(gyr[i].begin(), gyr[i].end());
      EXPECT_TRUE(m < 10.0 && mx < 40.0) << "IMU '" << name << "': |gyr| median " << m << ", max "
                                         << mx << ": not in rad/s (in deg/s?)";
    }
  }
  if (std::isfinite(max_force)) {
    EXPECT_TRUE(max_force < 5000.0 && min_force > -200.0 && max_force > 20.0)
        << "insole force spans [" << min_force << ", " << max_force << "]: not in N";
  }
  EXPECT_LT(max_cop, 0.5) << "a centre of pressure " << max_cop << " from the foot origin: not m";
  EXPECT_LT(worst_quat, 1e-3) << "a reference quaternion is not unit (|q| - 1 = " << worst_quat
                              << ")";
  EXPECT_LT(max_angle, 2.0 * M_PI + 0.1)
      << "a reference angle of " << max_angle << ": reference angles must come out in rad";
}

void check_end_of_stream(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  Frame frame;
  auto d = open_good(s, good.location, &frame);
  if (!d) return;
  std::size_t n = 0;
  bool more = true;
  const Caught c = catch_all([&] {
    while ((more = d->read(frame)) && n <= kMaxFrames) ++n;
  });
  ASSERT_EQ(c.outcome, Caught::Outcome::kReturned) << "reading " << describe(c);
  ASSERT_FALSE(more) << "read() never returned false";
  for (int i = 0; i < 3; ++i) {
    bool again = true;
    const Caught a = catch_all([&] { again = d->read(frame); });
    ASSERT_EQ(a.outcome, Caught::Outcome::kReturned)
        << "read() after the end of the stream " << describe(a) << " instead of returning false";
    EXPECT_FALSE(again) << "read() returned true again after signalling the end of the stream";
  }
}

void check_malformed(const Subject<SensorDriver>& s) {
  if (s.malformed_location.empty()) {
    GTEST_SKIP() << "no malformed sample given (--malformed FILE)";
  }
  auto d = make(s);
  Frame frame;
  std::size_t n = 0;
  const Caught c = catch_all([&] {
    d->open(s.malformed_location);
    frame.resize_for(d->layout());
    while (d->read(frame) && n <= kMaxFrames) ++n;
  });
  ASSERT_NE(c.outcome, Caught::Outcome::kReturned)
      << "the malformed sample '" << s.malformed_location << "' was read without an error (" << n
      << " frames)";
  EXPECT_NE(c.type.find("DataError"), std::string::npos)
      << "the malformed sample " << describe(c) << " instead of a kinfuse::DataError";
  const std::string file = std::filesystem::path(s.malformed_location).filename().string();
  EXPECT_NE(c.message.find(file), std::string::npos)
      << "the error does not name the file '" << file << "': " << c.message;
}

void check_errors(const Subject<SensorDriver>& s) {
  internal::check_factory_errors(s);
  // read() before open() is a usage error or the end of an empty stream, never a crash.
  auto d = make(s);
  Frame frame;
  const Caught early = catch_all([&] { (void)d->read(frame); });
  EXPECT_NE(early.outcome, Caught::Outcome::kOtherException)
      << "read() before open() " << describe(early) << " instead of a kinfuse::UsageError";
  const GoodSource good = good_source(s);
  if (good.usable && !good.location.empty()) {
    const std::string missing =
        (std::filesystem::path(good.location).parent_path() / "no_such_file_conformance.csv")
            .string();
    auto m = make(s);
    const Caught c = catch_all([&] { m->open(missing); });
    EXPECT_NE(c.type.find("DataError"), std::string::npos)
        << "opening a file that does not exist " << describe(c)
        << " instead of a kinfuse::DataError";
    EXPECT_NE(c.message.find("no_such_file_conformance.csv"), std::string::npos)
        << "the error for a missing file does not name it: " << c.message;
  }
}

void check_no_allocation(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  if (!internal::allocation_counting_ready()) return;
  Frame frame;
  auto d = open_good(s, good.location, &frame);
  if (!d) return;
  constexpr std::size_t kWarmUp = 5;       // a driver may allocate while its first frames arrive
  constexpr std::size_t kCounted = 20000;  // frames counted after the warm-up (at most)
  std::size_t n = 0;
  bool more = true;
  const Caught warm = catch_all([&] {
    while (n < kWarmUp && (more = d->read(frame))) ++n;
  });
  ASSERT_EQ(warm.outcome, Caught::Outcome::kReturned) << "reading " << describe(warm);
  if (!more) GTEST_SKIP() << source_text(good.location) << " has only " << n << " frames";
  std::size_t counted = 0;
  double sum = 0.0;
  const std::uint64_t before = internal::allocations_now();
  const Caught c = catch_all([&] {
    while (counted < kCounted && d->read(frame)) {
      ++counted;
      sum += frame.t;
    }
  });
  const std::uint64_t count = internal::allocations_now() - before;
  ASSERT_EQ(c.outcome, Caught::Outcome::kReturned) << "reading " << describe(c);
  EXPECT_EQ(count, 0u) << count << " heap allocations in " << counted
                       << " calls of read() after the first " << kWarmUp
                       << " frames (none allowed once the frame is sized, t sum " << sum << ")";
}

/// Body-frame angular rate of the rotation from a to b over dt: 2 log(a* b) / dt, rad/s.
Vec3 rate_between(const Quat& a, const Quat& b, double dt) {
  Quat d = (a.conjugate() * b).normalized();
  if (d.w() < 0.0) d.coeffs() = -d.coeffs();
  const Eigen::AngleAxisd aa(d);
  return aa.axis() * (aa.angle() / dt);
}

/// One reference source paired with the IMU of the same name: the body rates both give.
struct RatePairs {
  std::vector<Vec3> gyr;  ///< mean gyroscope rate over each interval, IMU frame
  std::vector<Vec3> ref;  ///< rate from consecutive reference orientations, reference body frame
};

void check_reference_rates(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  std::vector<std::string> names;  // the reference sources (a copy: the driver goes)
  std::vector<int> imu_of;         // per reference source: IMU index of the same name, or -1
  std::vector<RatePairs> pairs;
  Frame previous;
  bool have_previous = false;
  std::size_t n = 0;
  constexpr double kMinRate = 0.3;  // rad/s: slower intervals say little about the axis
  const bool ok = read_all(
      s, good.location,
      [&](const SensorDriver& d, const Frame& f) {
        if (imu_of.empty() && !d.layout().reference_quats.empty()) {
          const RecordingLayout& l = d.layout();
          names = l.reference_quats;
          for (const std::string& r : l.reference_quats) {
            const auto it = std::find(l.imu_sources.begin(), l.imu_sources.end(), r);
            imu_of.push_back(
                it == l.imu_sources.end() ? -1 : static_cast<int>(it - l.imu_sources.begin()));
          }
          pairs.resize(imu_of.size());
        }
        if (have_previous) {
          const double dt = f.t - previous.t;
          for (std::size_t r = 0; r < imu_of.size() && dt > 0.0; ++r) {
            if (imu_of[r] < 0) continue;
            const auto i = static_cast<std::size_t>(imu_of[r]);
            const ReferenceOrientation& a = previous.reference_quats[r];
            const ReferenceOrientation& b = f.reference_quats[r];
            const ImuSample& g0 = previous.imus[i];
            const ImuSample& g1 = f.imus[i];
            if (!a.valid || !b.valid || !g0.gyr.allFinite() || !g1.gyr.allFinite()) continue;
            const Vec3 gyr = 0.5 * (g0.gyr + g1.gyr);
            if (gyr.norm() < kMinRate) continue;
            const Vec3 ref = rate_between(a.q, b.q, dt);
            if (!ref.allFinite()) continue;
            pairs[r].gyr.push_back(gyr);
            pairs[r].ref.push_back(ref);
          }
        }
        previous = f;
        have_previous = true;
      },
      &n);
  if (!ok) return;
  int judged = 0;
  std::string skipped;
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    const RatePairs& p = pairs[r];
    constexpr std::size_t kMinPairs = 50;
    if (p.gyr.size() < kMinPairs) continue;
    // The rotation R that best maps the gyroscope rates onto the reference rates (Kabsch): the
    // constant mounting between the IMU frame and the frame the reference describes.
    Mat3 H = Mat3::Zero();
    Mat3 scatter = Mat3::Zero();
    for (std::size_t k = 0; k < p.gyr.size(); ++k) {
      H += p.gyr[k] * p.ref[k].transpose();
      scatter += p.gyr[k] * p.gyr[k].transpose();
    }
    // Rotation about one fixed axis only cannot tell a wrong component order from the right one.
    const Eigen::JacobiSVD<Mat3> axes(scatter);
    if (axes.singularValues()(1) < 0.02 * axes.singularValues()(0)) {
      skipped += (skipped.empty() ? "" : ", ") + names[r] + " (rotates about one axis only)";
      continue;
    }
    const Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 fix = Mat3::Identity();
    fix(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    const Mat3 R = svd.matrixV() * fix * svd.matrixU().transpose();
    std::vector<double> errors;
    std::vector<double> norms;
    for (std::size_t k = 0; k < p.gyr.size(); ++k) {
      errors.push_back((p.ref[k] - R * p.gyr[k]).norm());
      norms.push_back(p.ref[k].norm());
    }
    const double ratio = median(errors) / median(norms);
    ++judged;
    constexpr double kMaxRatio = 0.5;
    EXPECT_LT(ratio, kMaxRatio)
        << "reference orientation '" << names[r] << "' does not turn as IMU '" << names[r]
        << "' measures: the median rate mismatch is " << ratio
        << " of the median rate after the best constant mounting rotation (" << p.gyr.size()
        << " intervals above " << kMinRate
        << " rad/s): is the quaternion read in the wrong order (x y z w instead of w x y z) or "
           "conjugated?";
  }
  if (judged == 0) {
    GTEST_SKIP() << "no reference orientation to compare with a gyroscope (it needs a "
                    "<name>_ref_q source with an IMU source of the same name that turns about "
                    "more than one axis"
                 << (skipped.empty() ? "" : ": " + skipped) << ")";
  }
}

void check_description(const Subject<SensorDriver>& s) {
  KINFUSE_REQUIRE_GOOD_SOURCE(s, good);
  Frame frame;
  auto d = open_good(s, good.location, &frame);
  if (!d) return;
  std::string text;
  const Caught c = catch_all([&] { text = d->recording_description(); });
  ASSERT_EQ(c.outcome, Caught::Outcome::kReturned) << "recording_description() " << describe(c);
  if (text.empty()) return;  // the source carries none
  try {
    const YAML::Node root = YAML::Load(text);
    EXPECT_TRUE(root.IsMap() || root.IsNull())
        << "recording_description() is YAML but its top level is not a map (a description maps "
           "keys such as `recording:` or segment names to values)";
  } catch (const YAML::Exception& e) {
    std::istringstream lines(text);
    std::string line;
    for (int i = 0; i <= e.mark.line && std::getline(lines, line); ++i) {
    }
    ADD_FAILURE() << "recording_description() is not valid YAML: line " << e.mark.line + 1
                  << ", column " << e.mark.column + 1 << ": " << e.msg << " (the line reads '"
                  << line << "')";
  }
}
}  // namespace

void register_checks(const Subject<SensorDriver>& subject) {
  const std::string location = subject.good_location;
  internal::register_common_checks<SensorDriver>(
      subject, [location](const std::shared_ptr<SensorDriver>& d) {
        // Without a good source (nothing given, no sample declared, the empty location refused)
        // the rounds only construct and destroy the driver.
        const std::string where = location.empty() ? d->sample_location() : location;
        try {
          d->open(where);
        } catch (const Error&) {
          if (!location.empty()) throw;
          return;
        }
        Frame frame;
        frame.resize_for(d->layout());
        for (int i = 0; i < 5 && d->read(frame); ++i) {
        }
      });
  const auto s = std::make_shared<const Subject<SensorDriver>>(subject);
  const std::string suite = internal::suite_of(s->manifest);
  auto add = [&](const char* name, void (*check)(const Subject<SensorDriver>&)) {
    detail::register_check(suite, name, [s, check] { check(*s); });
  };
  add("errors_are_sdk_errors_with_messages", check_errors);
  add("timestamps_strictly_increase", check_timestamps);
  add("units_are_si", check_units);
  add("end_of_stream_signalled", check_end_of_stream);
  add("no_heap_allocation_in_read", check_no_allocation);
  add("reference_quaternions_follow_gyroscope", check_reference_rates);
  add("recording_description_is_valid_yaml", check_description);
  add("malformed_source_gives_data_error_naming_it", check_malformed);
}

}  // namespace kinfuse::conformance
