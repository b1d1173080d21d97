// The conformance suite in-process, as a plugin author would use it from a test program: broken
// policy, segment model and driver classes registered with register_checks(); the program
// checks that exactly the checks each one breaks fail (and that the suite counts right).
#include <cmath>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include "kinfuse/conformance.hpp"
#include "kinfuse/kinematics.hpp"

namespace kinfuse::conformance_self_test {
namespace {

/// Always the first candidate, never a no-load flag.
class StuckPolicy final : public SwitchingPolicy {
 public:
  explicit StuckPolicy(const Params&) {}
  static std::vector<ParamSpec> parameters() { return {}; }
  void configure(const std::vector<std::string>&, double) override {}
  RootDecision update(double, std::span<const double>) override { return RootDecision{}; }
};

/// Reads its mounting back conjugated, and its contact point drifts between calls.
class DriftingModel final : public SegmentModel {
 public:
  explicit DriftingModel(const Params& p)
      : q_si_(p.get_quat("q_si")), points_(p.get_vec3_map("points")) {}
  static std::vector<ParamSpec> parameters() {
    return {param_quat("q_si", Quat::Identity(), "IMU to segment rotation"),
            param_vec3_map("points", Vec3Map{}, "m", "IMU to each joint centre")};
  }
  Quat imu_to_segment() const override { return q_si_.conjugate(); }
  std::size_t point_count() const override { return points_.size(); }
  std::string_view point_name(std::size_t i) const override { return points_[i].first; }
  Vec3 point(std::size_t i) const override { return points_[i].second; }
  bool has_contact() const override { return true; }
  Vec3 contact_lever_arm(const InsoleSample*) const override {
    calls_ += 1.0;
    return Vec3(0.0, 0.08 + 1e-3 * calls_, 0.0);
  }

 private:
  Quat q_si_;
  Vec3Map points_;
  mutable double calls_ = 0.0;
};

/// A generator with acceleration in g, a repeated timestamp and an end of stream that does not
/// stay ended.
class SloppyGenerator final : public SensorDriver {
 public:
  explicit SloppyGenerator(const Params&) {}
  static std::vector<ParamSpec> parameters() { return {}; }
  void open(const std::string&) override {
    layout_.imu_sources = {"imu"};
    i_ = 0;
  }
  const RecordingLayout& layout() const override { return layout_; }
  bool read(Frame& frame) override {
    ++i_;
    if (i_ == 201) return false;  // the end ... that is followed by more frames
    if (i_ > 203) return false;
    frame.t = 0.01 * static_cast<double>(i_ % 50 == 0 ? i_ - 1 : i_);
    if (frame.imus.empty()) return false;
    frame.imus[0].acc = Vec3(0.0, 1.0, 0.0);  // in g
    frame.imus[0].gyr = Vec3(0.0, 0.0, 0.1);
    return true;
  }

 private:
  RecordingLayout layout_;
  int i_ = 0;
};

template <class Kind, class Class>
void register_class(const std::string& name) {
  conformance::Subject<Kind> s;
  s.manifest = s.registry = {name, Kind::kKind, "1.0.0"};
  s.parameters = Class::parameters();
  s.factory = [](const Params& p) -> std::shared_ptr<Kind> { return std::make_shared<Class>(p); };
  conformance::register_checks(s);
}

}  // namespace
}  // namespace kinfuse::conformance_self_test

int main() {
  using namespace kinfuse;
  using namespace kinfuse::conformance_self_test;
  register_class<SwitchingPolicy, StuckPolicy>("stuck_policy");
  register_class<SegmentModel, DriftingModel>("drifting_model");
  register_class<SensorDriver, SloppyGenerator>("sloppy_generator");

  std::ostringstream out;
  const conformance::RunSummary summary = conformance::run_checks_summary(out);
  std::cout << out.str();

  const std::set<std::string> expected = {
      "switching_policy/stuck_policy: names a loaded foot when one is loaded",
      "switching_policy/stuck_policy: flags no load periods",
      "segment_model/drifting_model: reversing direction swaps lever arms",
      "segment_model/drifting_model: geometry round trips through parameters",
      "sensor_driver/sloppy_generator: timestamps strictly increase",
      "sensor_driver/sloppy_generator: units are si",
      "sensor_driver/sloppy_generator: end of stream signalled",
  };
  std::set<std::string> failed;
  std::istringstream lines(out.str());
  for (std::string line; std::getline(lines, line);) {
    // "[FAIL] <kind>/<plugin>: <check>: <reason>" -> "<kind>/<plugin>: <check>"
    const std::string prefix = "[FAIL] ";
    if (line.rfind(prefix, 0) != 0) continue;
    const std::size_t first = line.find(": ", prefix.size());
    const std::size_t second = first == std::string::npos ? first : line.find(": ", first + 2);
    failed.insert(line.substr(
        prefix.size(), second == std::string::npos ? std::string::npos : second - prefix.size()));
  }
  bool ok = failed == expected && summary.failed == static_cast<int>(expected.size()) &&
            summary.passed > 0;
  for (const auto& e : expected) {
    if (!failed.count(e)) std::cout << "self test: expected to fail but did not: " << e << "\n";
  }
  for (const auto& f : failed) {
    if (!expected.count(f)) std::cout << "self test: failed unexpectedly: " << f << "\n";
  }
  std::cout << (ok ? "self test: OK" : "self test: WRONG") << "\n";
  return ok ? 0 : 1;
}
