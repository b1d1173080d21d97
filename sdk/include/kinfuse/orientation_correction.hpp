// An optional Filter capability (SDK 1.1): taking an orientation correction from outside the
// filter, such as a kinematic joint constraint between two segments (docs/joint_constraints.md).
//
// The paper's chain couples segments only through the joint acceleration handed on (eqs 8-11).
// A host that knows more (a hinge's axis seen from both segments, a body heading fused from
// several segments) hands a filter a pseudo-measurement of its orientation error with its
// uncertainty; the filter fuses it with its own covariance, as one more EKF update after its
// step. A filter takes part by deriving from OrientationCorrectable besides Filter; the host finds
// the capability with orientation_correction() (a dynamic_cast, done once when a chain is built).
// A filter without it is simply not corrected, and a chain that corrects nothing runs exactly as
// before (no call is made). Deriving from a second interface leaves Filter's virtual table as in
// SDK 1.0, so plugins built against 1.0 load unchanged and report "not supported".
//
// Frames: the correction is a rotation vector phi in the Earth frame E (rad): the measurement
// says the true orientation is exp(phi) ⊗ E_q, i.e. E_q rotated further by |phi| about phi/|phi|
// (conventions.md, Hamilton product). A heading-only correction is phi = psi * e_Y (Earth Y up).
//
// Invariants every implementation keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/filter_checks.cpp, suite `filter/<name>`; filters without the capability
// skip these checks):
// - corrections with a huge variance (1e12 rad^2) change the orientation by less than 1e-6 rad
//   [correction_with_huge_variance_changes_nothing];
// - a heading correction of psi with a variance far below orientation_covariance()'s heading
//   variance turns E_q about Earth Y by psi (to 2 %), and a rotation correction phi with a tiny
//   covariance moves E_q by exp(phi) (to 2 % of |phi|), wherever the filter has variance; E_q
//   stays unit [correction_with_tiny_variance_applies_rotation];
// - orientation_covariance() is finite and symmetric positive semi-definite before and after a
//   correction, a correction never increases its trace and a heading correction reduces the
//   heading variance; covariance() stays symmetric [orientation_covariance_stays_psd];
// - correct_orientation() and orientation_covariance() never allocate
//   [no_heap_allocation_in_correction];
// - a correction with a non-finite value, a variance that is not positive or (3x3 form) a
//   covariance that is not symmetric positive definite is refused (returns false) and changes
//   nothing; so is any correction before initialise() [bad_corrections_refused].
#pragma once

#include "kinfuse/export.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

class Filter;

/// One orientation pseudo-measurement, in the Earth frame E.
struct OrientationCorrection {
  /// What is measured.
  enum class Kind {
    kHeading,   ///< the heading only: a rotation psi about Earth +Y (one scalar row)
    kRotation,  ///< the full orientation error: a rotation vector phi in E (three rows)
  };
  Kind kind = Kind::kHeading;
  double heading = 0.0;                ///< psi, rad, about Earth +Y (kHeading)
  double heading_variance = 1.0;       ///< variance of psi, rad^2 (> 0)
  Vec3 rotation = Vec3::Zero();        ///< phi, rad, Earth frame (kRotation)
  Mat3 covariance = Mat3::Identity();  ///< covariance of phi, rad^2 (symmetric positive definite)
};

/// The capability: a filter that fuses OrientationCorrection pseudo-measurements.
class KINFUSE_SDK_EXPORT OrientationCorrectable {
 public:
  virtual ~OrientationCorrectable();

  /// The covariance of the current estimate's orientation error as an Earth-frame rotation
  /// vector (same convention as OrientationCorrection::rotation), rad^2, 3x3 symmetric PSD.
  /// A direction the filter treats as a fixed convention (no variance, e.g. the heading of a
  /// filter without a magnetometer) has zero variance; a filter may end that convention when a
  /// correction shows the host observes the direction (model_ekf restores its start-up heading
  /// variance at the first correction: kinfuse_filters/quat_rate_ekf.hpp).
  virtual Mat3 orientation_covariance() const = 0;

  /// Fuses `c` as an EKF update with the filter's own covariance (Kalman gain
  /// Sigma (Sigma + R)^-1 on the orientation, and on any state correlated with it), after the
  /// filter's last step; estimate() is updated. Returns false (nothing changed) before
  /// initialise() or for a non-finite value or a variance that is not positive definite. No
  /// allocation, no I/O, no throw.
  virtual bool correct_orientation(const OrientationCorrection& c) = 0;
};

/// The correction capability of `filter`, or nullptr if it has none (dynamic_cast; call once).
KINFUSE_SDK_EXPORT OrientationCorrectable* orientation_correction(Filter& filter);

}  // namespace kinfuse
