// read_calibration_input(): a recording read into memory for `kinfuse calibrate`, assembled by
// the same core::assemble_run() as `kinfuse run`.
#include <cmath>

#include "kinfuse/errors.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse_core/calibrate.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/eval/input_check.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/run_assembly.hpp"

namespace kinfuse::core::calib {

namespace fs = std::filesystem;

NominalSegment parse_nominal(const SegmentSpec& segment) {
  NominalSegment n;
  n.where = segment.where;
  RawParams keep;
  bool has_height = false;
  for (const auto& [key, value] : segment.model_params) {
    if (key == "q_si" || key == "points" || key == "imu_height" || key == "origin") {
      keep.emplace_back(key, value);
      has_height = has_height || key == "imu_height";
    }
  }
  std::vector<ParamSpec> specs;
  specs.push_back(param_quat("q_si", Quat::Identity(), "IMU -> segment"));
  specs.push_back(param_required("points", ParamType::kVec3Map, "m", "IMU -> joint centres"));
  specs.push_back(param_double("imu_height", 0.0, "m", -10.0, 10.0, "IMU above the sole"));
  specs.push_back(param_string("origin", "", {}, "point at the frame origin"));
  const Params p = validate("segment " + segment.name + " (" + segment.where + ")", specs, keep);
  n.q_si = p.get_quat("q_si").normalized();
  n.points = p.get_vec3_map("points");
  n.imu_height = has_height ? p.get_double("imu_height") : kMissing;
  n.origin = p.get_string("origin");
  return n;
}

namespace {

/// The description the run assembly applied, parsed again (it was applied to the topology, not
/// kept), so calibration_yaml() can write back what it does not estimate.
void read_chosen_description(const ChosenDescription& d, CalibrationInput& in) {
  in.description = RawValue();
  in.description.kind = RawValue::Kind::kMap;
  switch (d.source) {
    case DescriptionSource::kExplicit:
    case DescriptionSource::kBeside:
      in.description = load_config_file(d.file);
      in.description_name = d.file.string();
      break;
    case DescriptionSource::kDriver:
    case DescriptionSource::kText:
      in.description = parse_config_text(d.text, "<recording description>");
      in.description_name = "the recording's own description";
      break;
    case DescriptionSource::kNone:
      return;
  }
  if (in.description.kind != RawValue::Kind::kMap) {  // an empty file: no entries
    in.description = RawValue();
    in.description.kind = RawValue::Kind::kMap;
  }
}

}  // namespace

CalibrationInput read_calibration_input(const CalibrationRequest& request) {
  // The one run assembly of `kinfuse run` (run_assembly.hpp), stopping before the chain: plugin
  // paths, the driver opened on the recording, the one description, the overrides.
  RunInputs inputs;
  inputs.topology = request.topology;
  inputs.overrides = request.overrides;
  inputs.recording = request.recording.string();
  inputs.description = request.description;
  inputs.driver = request.driver;
  inputs.driver_params = request.driver_params;
  inputs.plugin_paths = request.plugin_paths;
  inputs.build_chain = false;
  AssembledRun run = assemble_run(inputs);
  const std::shared_ptr<SensorDriver>& driver = run.driver;

  CalibrationInput in;
  in.description_text = driver->recording_description();
  read_chosen_description(run.description, in);
  in.topology = std::move(run.topology);
  check_layout(in.topology, driver->layout(), request.recording.string(), true);  // no insole read
  in.recording = request.recording.string();

  const RecordingLayout& layout = driver->layout();
  const std::size_t n = in.topology.segments.size();
  std::vector<std::size_t> source(n, 0);
  for (std::size_t s = 0; s < n; ++s) {
    in.nominal.push_back(parse_nominal(in.topology.segments[s]));
    for (std::size_t i = 0; i < layout.imu_sources.size(); ++i)
      if (layout.imu_sources[i] == in.topology.segments[s].imu) source[s] = i;
  }
  in.gyr.assign(n, {});
  in.acc.assign(n, {});
  in.mag.assign(n, {});
  Frame frame;
  frame.resize_for(layout);
  eval::InputCheck check(in.topology, layout, in.recording);  // units, time, mounting
  while (driver->read(frame)) {
    check.add(frame);
    if (!in.t.empty() && !(frame.t > in.t.back()))
      throw DataError(in.recording + ": time does not increase at t = " + std::to_string(frame.t) +
                      " s (after " + std::to_string(in.t.back()) + " s)");
    in.t.push_back(frame.t);
    for (std::size_t s = 0; s < n; ++s) {
      const ImuSample& x = frame.imus[source[s]];
      const bool ok = x.fresh && x.gyr.allFinite() && x.acc.allFinite();
      in.gyr[s].push_back(ok ? x.gyr : Vec3::Constant(kMissing));
      in.acc[s].push_back(ok ? x.acc : Vec3::Constant(kMissing));
      in.mag[s].push_back(ok && x.mag.allFinite() ? x.mag : Vec3::Constant(kMissing));
    }
  }
  if (in.t.empty()) throw DataError(in.recording + ": the recording has no samples");
  in.input_warnings = check.warnings();
  in.recorded_from = eval::recorded_from_line(check.fingerprint());
  return in;
}

}  // namespace kinfuse::core::calib
