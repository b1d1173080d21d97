// The in-tree SegmentModel plugins (library `kinfuse_segments`): `rigid`, `foot` and `pivot`.
//
// Every model describes one segment by the rotation q_SI from its IMU frame to its segment frame
// (eqs 3-5) and by named attachment points, each given as the vector from the IMU to the point in
// the segment frame, m (docs/conventions.md, "Lever arms": r1 = entry point -> IMU, r2 = IMU ->
// exit point; SegmentModel::lever_arms() forms them from point()). All vectors are stored at
// construction; point() and contact_lever_arm() only read them and never allocate.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "kinfuse/params.hpp"
#include "kinfuse/segment_model.hpp"

namespace kinfuse::segments {

/// Shared part of the models: q_SI and the named points (parameters `q_si`, `points`).
class PointSetModel : public SegmentModel {
 public:
  /// Reads `q_si` and `points` from validated params; `owner` names the plugin in errors.
  /// Throws ParameterError("points") when `points` is empty.
  PointSetModel(const Params& params, std::string_view owner);

  /// S_q_I, IMU frame -> segment frame (eqs 3-5).
  Quat imu_to_segment() const override { return q_si_; }
  /// Number of named points.
  std::size_t point_count() const override { return points_.size(); }
  /// Name of point i.
  std::string_view point_name(std::size_t i) const override;
  /// Vector IMU -> point i in the segment frame, m. Throws UsageError if i is out of range.
  Vec3 point(std::size_t i) const override;

 protected:
  /// Index of the point named by string parameter `key`; throws ParameterError(key) naming the
  /// known points when it is not one of them.
  std::size_t require_point(const Params& params, std::string_view key) const;
  /// The parameter declarations every model shares (`q_si`, `points`).
  static std::vector<ParamSpec> common_parameters();

 private:
  Quat q_si_;
  std::vector<std::string> names_;
  std::vector<Vec3> points_;
  std::string owner_;
};

/// `rigid`: a segment without ground contact (shank, thigh, HAT, an arm segment). It can never
/// be the root of a chain.
class RigidSegment final : public PointSetModel {
 public:
  explicit RigidSegment(const Params& params);
  /// Parameters: `q_si` (quat, default identity), `points` (vec3_map, required).
  static std::vector<ParamSpec> parameters();

  /// False: no contact point with zero acceleration.
  bool has_contact() const override { return false; }
  /// Never valid for this model: throws UsageError (the engine calls it only when
  /// has_contact()).
  Vec3 contact_lever_arm(const InsoleSample* insole) const override;
};

/// `foot`: a foot with ground contact at the centre of pressure (paper section 2.4, eq 28).
///
/// The foot segment frame has its origin at the ankle joint centre (the point named by `origin`),
/// X anterior, Y superior, Z to the right. The IMU therefore sits at p_I = -points[origin] in that
/// frame. The sole is modelled as the plane Y = p_I.y - h, with h = `imu_height` the height of
/// the IMU above the sole. The centre of pressure c (insole, foot frame, m) is used through its X
/// and Z components only; its Y component is taken to lie on the sole. The contact lever arm
/// (eq 28, r_1,1 for the root foot; r_2,7 = -r_1,7 for the last foot of the chain) is
///     r1 = p_I - [c.x, p_I.y - h, c.z] = [p_I.x - c.x, h, p_I.z - c.z],
/// i.e. the vector from the COP on the sole to the IMU. Eq 28 writes r_1,1 = [COP_X, h, COP_Z]
/// with the COP measured relative to the IMU's projection on the sole; the form above is that
/// vector for a COP given in the ankle-centred foot frame. When the insole sample is missing
/// (no insole, or c.x / c.z not finite) `default_cop` is used instead.
class FootSegment final : public PointSetModel {
 public:
  explicit FootSegment(const Params& params);
  /// Parameters: `q_si`, `points`, `origin` (string: the point at the foot frame's origin;
  /// may be empty when `points` has exactly one entry), `imu_height` (m, required, eq 28 h),
  /// `default_cop` (vec3, foot frame, m, default [0, 0, 0] = below the ankle joint centre).
  static std::vector<ParamSpec> parameters();

  /// True: the foot in stance has a zero-acceleration contact point (eq 27).
  bool has_contact() const override { return true; }
  /// r1 from the centre of pressure on the sole to the IMU, foot frame, m (eq 28, see above).
  Vec3 contact_lever_arm(const InsoleSample* insole) const override;

  /// The IMU position in the foot frame (origin at the ankle joint centre), m.
  const Vec3& imu_position() const { return imu_position_; }

 private:
  Vec3 imu_position_;  // p_I = -points[origin]
  double imu_height_;  // h of eq 28
  Vec3 default_cop_;
};

/// `pivot`: a segment hinged to a point fixed in the world (a pendulum's first link). The pivot
/// has zero acceleration (eq 27), so the segment can be the root.
class PivotSegment final : public PointSetModel {
 public:
  explicit PivotSegment(const Params& params);
  /// Parameters: `q_si`, `points`, `pivot` (string, required: the point fixed in the world).
  static std::vector<ParamSpec> parameters();

  /// True: the pivot is a contact point with zero acceleration.
  bool has_contact() const override { return true; }
  /// r1 from the pivot to the IMU, segment frame, m: -points[pivot] (constant; insole ignored).
  Vec3 contact_lever_arm(const InsoleSample* insole) const override;

 private:
  Vec3 pivot_to_imu_;
};

}  // namespace kinfuse::segments
