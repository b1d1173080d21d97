// The SensorDriver plugin kind: a source of time-stamped IMU, insole and reference samples (a
// file, a live stream, a simulator).
//
// Lifecycle: the host calls open() once, reads layout(), sizes a Frame with
// Frame::resize_for(layout()), then calls read() until it returns false (end of stream), from one
// thread. Values come out in SI units (rad/s, m/s^2, N, m; magnetic field in uT or the source's
// normalised unit) in each sensor's own frame; missing values are NaN, never invented.
#pragma once

#include <string>

#include "kinfuse/plugin.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// A source of recording frames.
class KINFUSE_SDK_EXPORT SensorDriver : public Plugin {
 public:
  ~SensorDriver() override;
  PluginKind kind() const final { return PluginKind::kSensorDriver; }

  /// Opens the source at `location` (a file path for file drivers; may be empty for generators).
  /// Throws DataError naming the location if it cannot be opened or its header is malformed.
  virtual void open(const std::string& location) = 0;

  /// The streams this source provides; valid after open().
  virtual const RecordingLayout& layout() const = 0;

  /// Fills `frame` with the next time step and returns true, or returns false at the end of the
  /// stream. Timestamps strictly increase. Throws DataError naming the file and line (or stream
  /// position) on malformed data. Should not allocate once the frame is sized.
  virtual bool read(Frame& frame) = 0;

  /// The recording description (which source feeds which segment, q_SI, lever arms, body data)
  /// as YAML text in the configuration language, if the source carries one; empty otherwise.
  virtual std::string recording_description() const { return {}; }
};

}  // namespace kinfuse
