// Compact per-sample storage for smoothed runs (offline.hpp): what a chain step reads from a
// Frame (time, IMU samples, insole samples), without the reference streams, and the per-segment
// orientation estimates of a pass.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "kinfuse/smoothing.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse::core::offline {

/// The chain inputs of every frame: t, per IMU gyr/acc/mag (9 doubles) and the fresh flag, per
/// insole force and centre of pressure (4 doubles). 8 (1 + 9 I + 4 J) bytes per frame.
class SampleStore {
 public:
  /// `ring` = 0: every frame is kept (amortised allocation as the store grows); otherwise the
  /// last `ring` frames, in storage sized here (adding allocates nothing).
  SampleStore(std::size_t imus, std::size_t insoles, std::size_t ring = 0);

  /// Appends one frame (frame index size() before the call).
  void add(const Frame& f);
  /// Frames added so far (with a ring, only the last `ring` of them are held).
  std::size_t size() const { return count_; }
  /// Time of frame k, s.
  double t(std::size_t k) const { return data_[slot(k) * stride_]; }
  /// Writes frame k into `f` (sized for the layout). No allocation.
  void load(std::size_t k, Frame& f) const;
  /// Writes frame k of the time-reversed recording (smoothing.hpp) into `f`: time mirrored as
  /// t_mirror - t and the gyroscope negated. No allocation.
  void load_reversed(std::size_t k, Frame& f, double t_mirror) const;
  /// Bytes held.
  std::size_t bytes() const { return data_.capacity() * sizeof(double) + fresh_.capacity(); }

 private:
  std::size_t slot(std::size_t k) const { return ring_ > 0 ? k % ring_ : k; }
  std::size_t imus_, insoles_, stride_, ring_;
  std::size_t count_ = 0;
  std::vector<double> data_;
  std::vector<std::uint8_t> fresh_;
};

/// One pass's orientation estimates of the smoothed segments: per frame and segment E_q
/// (4 doubles) and the upper triangle of its smoothing covariance (6 floats: a weight needs no
/// more precision). 56 bytes per frame and segment.
class EstimateStore {
 public:
  /// Storage for `frames` frames; with `ring` set, frame k is kept in slot k % frames.
  EstimateStore(std::size_t segments, std::size_t frames, bool ring = false);
  /// Stores the estimate of segment s at frame k.
  void set(std::size_t k, std::size_t s, const OrientationEstimate& e);
  /// The estimate of segment s at frame k.
  OrientationEstimate get(std::size_t k, std::size_t s) const;
  /// Only the orientation of segment s at frame k.
  Quat q(std::size_t k, std::size_t s) const;
  std::size_t bytes() const {
    return q_.capacity() * sizeof(double) + p_.capacity() * sizeof(float);
  }

 private:
  std::size_t index(std::size_t k, std::size_t s) const {
    return (ring_ ? k % frames_ : k) * segments_ + s;
  }
  std::size_t segments_, frames_;
  bool ring_;
  std::vector<double> q_;
  std::vector<float> p_;
};

}  // namespace kinfuse::core::offline
