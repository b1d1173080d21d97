// Out-of-line destructors (the key functions that pin each interface's type information in the
// SDK library) and the non-virtual helpers of the interfaces.
#include "kinfuse/filter.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kinfuse {

Plugin::~Plugin() = default;
Filter::~Filter() = default;
SegmentModel::~SegmentModel() = default;
SensorDriver::~SensorDriver() = default;
SwitchingPolicy::~SwitchingPolicy() = default;

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::kFilter:
      return "filter";
    case PluginKind::kSegmentModel:
      return "segment_model";
    case PluginKind::kSensorDriver:
      return "sensor_driver";
    case PluginKind::kSwitchingPolicy:
      return "switching_policy";
  }
  return "unknown";
}

bool parse_plugin_kind(std::string_view text, PluginKind* kind) {
  for (PluginKind k : {PluginKind::kFilter, PluginKind::kSegmentModel, PluginKind::kSensorDriver,
                       PluginKind::kSwitchingPolicy}) {
    if (text == to_string(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

LeverArms SegmentModel::lever_arms(int entry, int exit, const InsoleSample* insole) const {
  LeverArms arms;
  if (entry == kContactPoint) {
    arms.r1 = contact_lever_arm(insole);
  } else if (entry >= 0) {
    arms.r1 = -point(static_cast<std::size_t>(entry));  // entry point -> IMU
  }
  if (exit == kContactPoint) {
    arms.r2 = -contact_lever_arm(insole);  // IMU -> contact point
  } else if (exit >= 0) {
    arms.r2 = point(static_cast<std::size_t>(exit));  // IMU -> exit point
  }
  return arms;
}

int SegmentModel::find_point(std::string_view name) const {
  for (std::size_t i = 0; i < point_count(); ++i) {
    if (point_name(i) == name) return static_cast<int>(i);
  }
  return kNoPoint;
}

}  // namespace kinfuse
