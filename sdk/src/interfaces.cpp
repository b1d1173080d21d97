// Out-of-line destructors (the key functions that pin each interface's type information in the
// SDK library) and the non-virtual helpers of the interfaces.
#include <ostream>

#include "kinfuse/file_recording_driver.hpp"
#include "kinfuse/filter.hpp"
#include "kinfuse/heading_shift.hpp"
#include "kinfuse/orientation_correction.hpp"
#include "kinfuse/orientation_follower.hpp"
#include "kinfuse/plugin.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/switching_policy.hpp"

namespace kinfuse {

Plugin::~Plugin() = default;
Filter::~Filter() = default;
OrientationCorrectable::~OrientationCorrectable() = default;
HeadingShiftable::~HeadingShiftable() = default;
OrientationFollower::~OrientationFollower() = default;
FileRecordingDriver::~FileRecordingDriver() = default;
SegmentModel::~SegmentModel() = default;
SensorDriver::~SensorDriver() = default;
SwitchingPolicy::~SwitchingPolicy() = default;
ImuContactPolicy::~ImuContactPolicy() = default;

OrientationCorrectable* orientation_correction(Filter& filter) {
  return dynamic_cast<OrientationCorrectable*>(&filter);
}

HeadingShiftable* heading_shift(Filter& filter) {
  return dynamic_cast<HeadingShiftable*>(&filter);
}

OrientationFollower* orientation_follower(Filter& filter) {
  return dynamic_cast<OrientationFollower*>(&filter);
}

ImuContactPolicy* imu_contacts(SwitchingPolicy& policy) {
  return dynamic_cast<ImuContactPolicy*>(&policy);
}

FileRecordingDriver* file_recording_driver(SensorDriver& driver) {
  return dynamic_cast<FileRecordingDriver*>(&driver);
}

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

LeverArms SegmentModel::lever_arms(PointId entry, PointId exit, const InsoleSample* insole) const {
  LeverArms arms;
  if (entry.is_contact()) {
    arms.r1 = contact_lever_arm(insole);
  } else if (entry.is_point()) {
    arms.r1 = -point(entry.index());  // entry point -> IMU
  }
  if (exit.is_contact()) {
    arms.r2 = -contact_lever_arm(insole);  // IMU -> contact point
  } else if (exit.is_point()) {
    arms.r2 = point(exit.index());  // IMU -> exit point
  }
  return arms;
}

PointId SegmentModel::find_point(std::string_view name) const {
  for (std::size_t i = 0; i < point_count(); ++i) {
    if (point_name(i) == name) return PointId(i);
  }
  return PointId::none();
}

std::ostream& operator<<(std::ostream& os, PointId p) {
  if (p.is_contact()) return os << "contact";
  if (p.is_none()) return os << "none";
  return os << "point " << p.index();
}

}  // namespace kinfuse
