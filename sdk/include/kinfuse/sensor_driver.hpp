// The SensorDriver plugin kind: a source of time-stamped IMU, insole and reference samples (a
// file, a live stream, a simulator).
//
// Lifecycle: the host calls open() once, reads layout(), sizes a Frame with
// Frame::resize_for(layout()), then calls read() until it returns false (end of stream), from one
// thread. Values come out in SI units (rad/s, m/s^2, N, m, rad; magnetic field in uT or the
// source's normalised unit) in each sensor's own frame; missing values are NaN, never invented.
// The frames, signs, quaternion order and the recording format are those of the project's
// docs/conventions.md and docs/data-format.md (installed as share/kinfuse/docs/). Concurrency:
// see plugin.hpp (distinct instances may run on different threads; one instance is used by one
// thread at a time; no mutable state shared across instances).
//
// Invariants every driver keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/driver_checks.cpp, suite `sensor_driver/<name>`) on a well-formed sample
// source: the one given (`kinfuse conformance --good FILE`), else sample_location(), else the
// empty location for a generator; with none of these the checks that need one are skipped with a
// hint naming --good FILE:
// - Frame::t is finite and strictly increasing, and the stream has at least one frame
//   [timestamps_strictly_increase];
// - units are SI: time in s, |acc| about 9.81 m/s^2, rates in rad/s, forces in N, positions in
//   m, reference angles in rad, reference quaternions of unit norm [units_are_si];
// - a reference orientation whose source is also an IMU source turns at the rate that IMU's
//   gyroscope measures (up to a constant mounting rotation): a quaternion read in the wrong
//   component order (x y z w for w x y z) or conjugated fails
//   [reference_quaternions_follow_gyroscope];
// - read() returns false at the end, and again on every later call, never throwing
//   [end_of_stream_signalled];
// - read() does not allocate once the frame is sized (after the first few frames)
//   [no_heap_allocation_in_read];
// - recording_description() is empty or well-formed YAML whose top level is a map
//   [recording_description_is_valid_yaml];
// - a malformed source gives DataError naming the file
// [malformed_source_gives_data_error_naming_it];
// - a missing file gives DataError naming it; parameter errors are kinfuse errors
//   [errors_are_sdk_errors_with_messages].
#pragma once

#include <string>

#include "kinfuse/plugin.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// A source of recording frames.
class KINFUSE_SDK_EXPORT SensorDriver : public Plugin {
 public:
  /// This interface's plugin kind.
  static constexpr PluginKind kKind = PluginKind::kSensorDriver;
  ~SensorDriver() override;
  PluginKind kind() const final { return kKind; }

  /// Opens the source at `location` (a file path for file drivers; may be empty for generators).
  /// Throws DataError naming the location if it cannot be opened or its header is malformed.
  virtual void open(const std::string& location) = 0;

  /// The streams this source provides; valid after open().
  virtual const RecordingLayout& layout() const = 0;

  /// Fills `frame` with the next time step and returns true, or returns false at the end of the
  /// stream (and on every call after it). Timestamps strictly increase. Throws DataError naming
  /// the file and line (or stream position) on malformed data. Does not allocate once the frame
  /// is sized (a driver may allocate while it reads its first few frames).
  virtual bool read(Frame& frame) = 0;

  /// The recording description (which source feeds which segment, q_SI, lever arms, body data)
  /// as YAML text in the configuration language (docs/configuration.md), if the source carries
  /// one; empty otherwise. Valid after open().
  virtual std::string recording_description() const { return {}; }

  /// A well-formed sample source that ships with the driver (a location open() accepts, e.g. a
  /// file installed beside the library), or empty if it has none (the default). The conformance
  /// suite reads it when no sample is given (`kinfuse conformance` without --good FILE).
  virtual std::string sample_location() const { return {}; }
};

}  // namespace kinfuse
