// The SegmentModel plugin kind: the geometry of one segment (paper sections 2.2 and 2.4).
//
// A segment has an IMU, mounted with q_SI (IMU frame to segment frame, eqs 3-5), and named
// attachment points: its joint centres (and, for a pendulum, its pivot), each given as the vector
// from the IMU to that point in the segment frame. The engine resolves point names to indices
// once, when it builds the chain; during a run it asks only for lever arms by index, which must
// not allocate. The engine never computes geometry itself.
//
// Direction of travel: when the walk through the chain enters a segment through point `entry`
// and leaves through point `exit`, r1 runs from the entry point to the IMU and r2 from the IMU
// to the exit point (eqs 2 and 8). Walking the other way swaps the roles: the old exit becomes
// the entry, so r1' = -r2 and r2' = -r1.
#pragma once

#include <cstddef>
#include <string_view>

#include "kinfuse/plugin.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// The lever arms of one pass through a segment, in the segment frame, m.
struct LeverArms {
  Vec3 r1 = Vec3::Zero();  ///< S_r1: entry point (joint centre or contact point) to the IMU
  Vec3 r2 = Vec3::Zero();  ///< S_r2: IMU to the exit point (zero where the walk ends here)
};

/// Index meaning "the ground contact point" in place of an attachment point.
inline constexpr int kContactPoint = -1;
/// Index meaning "no exit" (the walk ends at this segment).
inline constexpr int kNoPoint = -2;

/// One segment's geometry and contact model.
class KINFUSE_SDK_EXPORT SegmentModel : public Plugin {
 public:
  ~SegmentModel() override;
  PluginKind kind() const final { return PluginKind::kSegmentModel; }

  /// S_q_I: rotates IMU-frame vectors into the segment frame (eqs 3-5).
  virtual Quat imu_to_segment() const = 0;

  /// Number of named attachment points (joint centres, pivot).
  virtual std::size_t point_count() const = 0;
  /// Name of point i (0 <= i < point_count()).
  virtual std::string_view point_name(std::size_t i) const = 0;
  /// Vector from the IMU to point i, segment frame, m.
  virtual Vec3 point(std::size_t i) const = 0;

  /// True when the segment can be the root of the chain: it has a contact point with zero
  /// acceleration (a foot in stance, eq 27-28; a pendulum's fixed pivot).
  virtual bool has_contact() const = 0;
  /// S_r1 of the root (eq 28): from the contact point to the IMU, segment frame, m. `insole` is
  /// this segment's insole sample where it has one (centre of pressure in the segment frame), or
  /// nullptr. Only called when has_contact(). No allocation.
  virtual Vec3 contact_lever_arm(const InsoleSample* insole) const = 0;

  /// The lever arms for a pass entering through `entry` and leaving through `exit` (point
  /// indices, kContactPoint for the ground contact, kNoPoint for none). No allocation.
  LeverArms lever_arms(int entry, int exit, const InsoleSample* insole = nullptr) const;

  /// Index of the point named `name`, or kNoPoint.
  int find_point(std::string_view name) const;
};

}  // namespace kinfuse
