// Basic quantities shared by every plugin kind.
//
// Conventions (docs/conventions.md, installed as share/kinfuse/docs/conventions.md; derived from
// the project's method notes): Hamilton quaternions; a segment's orientation `q` rotates
// segment-frame vectors into the Earth frame E (v_E = q v_S q*); E is Y up with gravity
// g_E = [0, -9.81, 0] m/s^2; SI units everywhere inside the code (s, m, rad, rad/s, m/s^2, N).
// Eigen stores quaternions as x y z w internally (Quat::coeffs()); in files and on the command
// line they are always written scalar first, w x y z: build a Quat from file values with
// Quat(w, x, y, z), never from a coeffs() array. Recordings: docs/data-format.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace kinfuse {

using Vec3 = Eigen::Vector3d;     ///< a 3-vector in the frame its name says
using Mat3 = Eigen::Matrix3d;     ///< a 3x3 matrix (rotation, covariance block)
using Quat = Eigen::Quaterniond;  ///< a Hamilton unit quaternion

/// Standard gravity, m/s^2, as the paper uses it (eq 7).
inline constexpr double kGravity = 9.81;

/// Gravity in the Earth frame, g_E = [0, -9.81, 0] m/s^2 (eq 7).
inline Vec3 gravity_earth() {
  return Vec3(0.0, -kGravity, 0.0);
}

/// A quiet NaN, the marker of a missing value in every sample type.
inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

/// One IMU sample, already in SI units, in the IMU frame I (the driver does not rotate it).
struct ImuSample {
  Vec3 gyr{kMissing, kMissing, kMissing};  ///< angular rate I_omega, rad/s
  Vec3 acc{kMissing, kMissing, kMissing};  ///< specific force I_a, m/s^2 (+9.81 up at rest, eq 6)
  Vec3 mag{kMissing, kMissing, kMissing};  ///< magnetic field I_B, any consistent unit (uT here)
  bool fresh = true;  ///< false when the source repeats its previous sample (`imu_new` = 0)
};

/// One instrumented-insole sample of one foot.
struct InsoleSample {
  double force = kMissing;                 ///< vertical ground-reaction force, N
  Vec3 cop{kMissing, kMissing, kMissing};  ///< centre of pressure in the foot segment frame, m
};

/// One reference orientation (optical motion capture), if the recording has one.
struct ReferenceOrientation {
  Quat q = Quat::Identity();  ///< unit quaternion: sensor or segment frame to the reference world
                              ///< (not E); from the columns `<src>_ref_q{w,x,y,z}` in that order
  bool valid = false;         ///< false where the reference is missing in this row
};

/// What a source provides: the names of its streams, fixed once a driver is opened.
/// Index i of Frame::imus belongs to imu_sources[i], and so on.
struct RecordingLayout {
  std::vector<std::string> imu_sources;      ///< e.g. "r_shank", "seg2", "imu"
  std::vector<std::string> insole_sources;   ///< e.g. "r_insole"
  std::vector<std::string> reference_quats;  ///< sources with `<name>_ref_q{w,x,y,z}` columns
  /// Other reference streams, each named by its full column name, unit suffix included (e.g.
  /// "r_knee_ref_angle_flex_deg", "pelvis_ref_pos_x_m"). The name keeps the file's unit, but the
  /// values in Frame::reference_scalars are always SI: a `_ref_angle_<axis>_deg` column holds
  /// degrees in the file and arrives in rad (the driver multiplies by pi/180; the conformance
  /// check units_are_si fails an angle above 2 pi); positions in m. Unrecognised columns (e.g.
  /// BROAD's `movement`) pass unchanged.
  std::vector<std::string> reference_scalars;
};

/// One time step of a recording: every stream's value at time t. A driver sizes the vectors once
/// (from its layout) and refills them in place, so reading a frame allocates nothing.
struct Frame {
  double t = 0.0;                                     ///< time, s (strictly increasing)
  std::vector<ImuSample> imus;                        ///< one per RecordingLayout::imu_sources
  std::vector<InsoleSample> insoles;                  ///< one per insole source
  std::vector<ReferenceOrientation> reference_quats;  ///< one per reference orientation source
  std::vector<double> reference_scalars;              ///< one per reference scalar, SI (rad, m);
                                                      ///< NaN = missing

  /// Sizes every vector for `layout` (call once, before the first read).
  void resize_for(const RecordingLayout& layout) {
    imus.resize(layout.imu_sources.size());
    insoles.resize(layout.insole_sources.size());
    reference_quats.resize(layout.reference_quats.size());
    reference_scalars.resize(layout.reference_scalars.size());
  }
};

/// True when every component of v is finite (no NaN, no infinity).
inline bool all_finite(const Vec3& v) {
  return v.allFinite();
}

}  // namespace kinfuse
