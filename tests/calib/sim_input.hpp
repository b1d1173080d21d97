// Builds a calibration input straight from the simulator (no file): the topology
// configs/lower_body_7.yaml merged with the walker's (nominal) description, and every frame's
// IMU samples. Also gives the true mounting for comparison.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "kinfuse_core/calibrate.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/topology.hpp"
#include "kinfuse_sim/walker.hpp"

namespace kinfuse::calib_test {

inline std::filesystem::path source_dir() {
  return KINFUSE_SOURCE_DIR;
}

/// A 4 km/h treadmill walk with the given mounting errors; `minutes` long.
inline sim::WalkConfig walk(double minutes, double mount_deg, double lever_m, double soft_tissue,
                            std::uint64_t seed = 1) {
  sim::WalkConfig c;
  c.duration_s = 60.0 * minutes;
  c.seed = seed;
  c.imu_errors = sim::default_imu_errors();  // as the plugin: noise, biases, scale errors
  c.mount_error_rad = mount_deg * 3.14159265358979323846 / 180.0;
  c.lever_arm_error_m = lever_m;
  c.soft_tissue = soft_tissue;
  return c;
}

/// Runs the walker and fills a CalibrationInput; `edit(i, t, frame)` may change a frame first
/// and returns false to drop it.
inline core::calib::CalibrationInput make_input(
    sim::Walker& w, const std::function<bool(std::size_t, Frame&)>& edit = {}) {
  core::calib::CalibrationInput in;
  in.topology = core::load_topology(source_dir() / "configs" / "lower_body_7.yaml");
  core::apply_description(in.topology,
                          core::parse_config_text(w.description_yaml(), "sim description"));
  in.recording = "simulated walk";
  const std::size_t ns = in.topology.segments.size();
  std::vector<int> src(ns, -1);
  for (std::size_t s = 0; s < ns; ++s) {
    in.nominal.push_back(core::calib::parse_nominal(in.topology.segments[s]));
    for (std::size_t i = 0; i < w.layout().imu_sources.size(); ++i)
      if (w.layout().imu_sources[i] == in.topology.segments[s].imu) src[s] = static_cast<int>(i);
  }
  in.gyr.assign(ns, {});
  in.acc.assign(ns, {});
  in.mag.assign(ns, {});
  Frame f;
  f.resize_for(w.layout());
  for (std::size_t i = 0; w.next(f); ++i) {
    if (edit && !edit(i, f)) continue;
    in.t.push_back(f.t);
    for (std::size_t s = 0; s < ns; ++s) {
      in.gyr[s].push_back(f.imus[static_cast<std::size_t>(src[s])].gyr);
      in.acc[s].push_back(f.imus[static_cast<std::size_t>(src[s])].acc);
      in.mag[s].push_back(f.imus[static_cast<std::size_t>(src[s])].mag);
    }
  }
  return in;
}

/// The walker's segment index of a topology segment name.
inline int sim_segment(const std::string& name) {
  for (int s = 0; s < sim::kSegmentCount; ++s)
    if (name == sim::segment_name(s)) return s;
  return -1;
}

}  // namespace kinfuse::calib_test
