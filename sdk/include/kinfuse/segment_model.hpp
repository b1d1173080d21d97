// The SegmentModel plugin kind: the geometry of one segment (paper sections 2.2 and 2.4).
//
// A segment has an IMU, mounted with q_SI (IMU frame to segment frame, eqs 3-5), and named
// attachment points: its joint centres (and, for a pendulum, its pivot), each given as the vector
// from the IMU to that point in the segment frame. The engine resolves point names to PointIds
// once, when it builds the chain; during a run it asks only for lever arms by PointId, which must
// not allocate. The engine never computes geometry itself.
//
// Direction of travel: when the walk through the chain enters a segment through point `entry`
// and leaves through point `exit`, r1 runs from the entry point to the IMU and r2 from the IMU
// to the exit point (eqs 2 and 8). Walking the other way swaps the roles: the old exit becomes
// the entry, so r1' = -r2 and r2' = -r1.
//
// Invariants, each enforced by the conformance check named in brackets
// (sdk/conformance/src/segment_checks.cpp, suite `segment_model/<name>`):
// - lever_arms(b, a) = {-r2, -r1} of lever_arms(a, b), and r1 + r2 is the vector from the entry
//   to the exit point whatever the IMU's place; a pass that ends here has r2 = 0
//   [reversing_direction_swaps_lever_arms];
// - imu_to_segment(), point() and the points' names read back exactly what the parameters gave,
//   and a model built from its own parameters written back (to_raw) has the same geometry; an
//   unknown name gives PointId::none() [geometry_round_trips_through_parameters];
// - contact_lever_arm() is finite, also with a missing (NaN) insole sample
//   [reversing_direction_swaps_lever_arms];
// - lever_arms() and contact_lever_arm() never allocate [no_heap_allocation_in_lever_arms];
// - parameter errors are kinfuse::ParameterError with a message
// [errors_are_sdk_errors_with_messages]. Threading: see plugin.hpp (distinct instances may run
// concurrently; one instance is used by one thread at a time). The geometry is fixed at
// construction, so the const queries are also safe to call from several threads at once.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <limits>
#include <string_view>

#include "kinfuse/plugin.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// The lever arms of one pass through a segment, in the segment frame, m.
struct LeverArms {
  Vec3 r1 = Vec3::Zero();  ///< S_r1: entry point (joint centre or contact point) to the IMU
  Vec3 r2 = Vec3::Zero();  ///< S_r2: IMU to the exit point (zero where the walk ends here)
};

/// Where a pass through a segment enters or leaves it: one of the model's named attachment points
/// (by its index, 0 <= index < point_count()), the ground contact point (PointId::contact(), for
/// a root or the last foot of a chain: eqs 27-28), or none (PointId::none(): the walk starts or
/// ends at this segment without a point). Default-constructed it is none().
class PointId {
 public:
  /// None (no point).
  constexpr PointId() = default;
  /// Attachment point `index` of the model (0 <= index < point_count()).
  constexpr explicit PointId(std::size_t index) : value_(index) {}
  /// The ground contact point (SegmentModel::contact_lever_arm()).
  static constexpr PointId contact() { return from_raw(kContactValue); }
  /// No point: the pass starts or ends here.
  static constexpr PointId none() { return from_raw(kNoneValue); }

  /// True for an attachment point (not contact(), not none()).
  constexpr bool is_point() const { return value_ < kContactValue; }
  /// True for contact().
  constexpr bool is_contact() const { return value_ == kContactValue; }
  /// True for none().
  constexpr bool is_none() const { return value_ == kNoneValue; }
  /// The attachment point's index; meaningful only when is_point().
  constexpr std::size_t index() const { return value_; }

  friend constexpr bool operator==(PointId, PointId) = default;

 private:
  static constexpr std::size_t kNoneValue = std::numeric_limits<std::size_t>::max();
  static constexpr std::size_t kContactValue = kNoneValue - 1;
  static constexpr PointId from_raw(std::size_t v) {
    PointId p;
    p.value_ = v;
    return p;
  }
  std::size_t value_ = kNoneValue;
};

/// Writes "point 2", "contact" or "none" (for messages and test output).
KINFUSE_SDK_EXPORT std::ostream& operator<<(std::ostream& os, PointId p);

/// One segment's geometry and contact model.
class KINFUSE_SDK_EXPORT SegmentModel : public Plugin {
 public:
  /// This interface's plugin kind.
  static constexpr PluginKind kKind = PluginKind::kSegmentModel;
  ~SegmentModel() override;
  PluginKind kind() const final { return kKind; }

  /// S_q_I: rotates IMU-frame vectors into the segment frame (eqs 3-5); a unit quaternion.
  virtual Quat imu_to_segment() const = 0;

  /// Number of named attachment points (joint centres, pivot).
  virtual std::size_t point_count() const = 0;
  /// Name of point i (0 <= i < point_count()), as the configuration spells it.
  virtual std::string_view point_name(std::size_t i) const = 0;
  /// Vector from the IMU to point i (0 <= i < point_count()), segment frame, m.
  virtual Vec3 point(std::size_t i) const = 0;

  /// True when the segment can be the root of the chain: it has a contact point with zero
  /// acceleration (a foot in stance, eq 27-28; a pendulum's fixed pivot).
  virtual bool has_contact() const = 0;
  /// S_r1 of the root (eq 28): from the contact point to the IMU, segment frame, m. `insole` is
  /// this segment's insole sample where it has one (centre of pressure in the segment frame), or
  /// nullptr. Only called when has_contact(). Finite for a missing (NaN) sample. No allocation.
  virtual Vec3 contact_lever_arm(const InsoleSample* insole) const = 0;

  /// The lever arms for a pass entering through `entry` and leaving through `exit`
  /// (PointId::contact() for the ground contact, PointId::none() for none: r1 or r2 is then
  /// zero). No allocation.
  LeverArms lever_arms(PointId entry, PointId exit, const InsoleSample* insole = nullptr) const;

  /// The attachment point named `name`, or PointId::none().
  PointId find_point(std::string_view name) const;
};

}  // namespace kinfuse
