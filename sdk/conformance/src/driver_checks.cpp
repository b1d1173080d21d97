// Conformance checks of the SensorDriver kind (sensor_driver.hpp): timestamps, SI units, end of
// stream, errors naming the source.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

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

/// Opens the good source; fails the check (returning null) if that throws.
std::shared_ptr<SensorDriver> open_good(const Subject<SensorDriver>& s, Frame* frame) {
  auto d = make(s);
  const Caught c = catch_all([&] { d->open(s.good_location); });
  if (c.outcome != Caught::Outcome::kReturned) {
    ADD_FAILURE() << "opening " << source_text(s.good_location) << " " << describe(c)
                  << (s.good_location.empty() ? " (give a sample with --good FILE)" : "");
    return nullptr;
  }
  frame->resize_for(d->layout());
  return d;
}

/// Reads every frame of the good source, calling `on_frame` on each; false after a failure.
template <class F>
bool read_all(const Subject<SensorDriver>& s, F&& on_frame, std::size_t* count) {
  Frame frame;
  auto d = open_good(s, &frame);
  if (!d) return false;
  *count = 0;
  for (;;) {
    bool more = false;
    const Caught c = catch_all([&] { more = d->read(frame); });
    if (c.outcome != Caught::Outcome::kReturned) {
      ADD_FAILURE() << "reading frame " << *count << " of " << source_text(s.good_location) << " "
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
  double previous = -INFINITY;
  std::size_t bad = 0;
  std::string first_bad;
  std::size_t index = 0;
  std::size_t n = 0;
  const bool ok = read_all(
      s,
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
  EXPECT_GT(n, 0u) << source_text(s.good_location) << " gave no frame at all";
  EXPECT_EQ(bad, 0u) << bad << " timestamps do not strictly increase; first at " << first_bad;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void check_units(const Subject<SensorDriver>& s) {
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
      s,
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
    if (ok) ADD_FAILURE() << source_text(s.good_location) << " gave no frame at all";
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
  Frame frame;
  auto d = open_good(s, &frame);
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
  if (!s.good_location.empty()) {
    const std::string missing =
        (std::filesystem::path(s.good_location).parent_path() / "no_such_file_conformance.csv")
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

}  // namespace

void register_checks(const Subject<SensorDriver>& subject) {
  const std::string location = subject.good_location;
  internal::register_common_checks<SensorDriver>(
      subject, [location](const std::shared_ptr<SensorDriver>& d) {
        d->open(location);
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
  add("malformed_source_gives_data_error_naming_it", check_malformed);
}

}  // namespace kinfuse::conformance
