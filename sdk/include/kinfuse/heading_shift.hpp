// An optional Filter capability (SDK 1.2): turning the filter's heading convention.
//
// Without an absolute heading reference (no magnetometer, or every one withheld) a chain's
// headings are defined only up to one common rotation about Earth Y, a gauge that no
// measurement observes. Corrections that are each right relative to a neighbour can still turn
// the whole body: the joint acceleration handed on (eqs 8-11) moves the child only, and where
// the stance and swing models want slightly different relative headings the two legs' roots
// take turns pulling the body round. A host that fixes the gauge (kinfuse: `heading_gauge:
// gyro`, docs/joint_constraints.md) turns every segment's estimate back by one common angle.
// A shift is a change of convention, not a measurement: the filter's state and covariance are
// rotated with it, no information is added or removed.
//
// A filter takes part by deriving from HeadingShiftable besides Filter; the host finds the
// capability with heading_shift() (a dynamic_cast, done once when a chain is built). Plugins
// built against SDK 1.0 or 1.1 load unchanged and report "not supported".
//
// Invariants every implementation keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/filter_checks.cpp, suite `filter/<name>`; filters without the capability
// skip these checks):
// - shift_heading(psi) turns E_q about Earth Y by psi (to 1e-9 rad) and keeps it unit; with
//   OrientationCorrectable, orientation_covariance() becomes R_Y(psi) Sigma R_Y(psi)^T (its
//   trace and heading variance unchanged) [heading_shift_turns_without_information];
// - stepping on after a shift gives the unshifted filter's estimates turned by psi, for inputs
//   without an Earth-frame part (no a1) [heading_shift_commutes_with_step];
// - a shift followed by the opposite one restores E_q; a non-finite psi, or any shift before
//   initialise(), is refused (returns false) and changes nothing [bad_heading_shifts_refused];
// - shift_heading() never allocates [no_heap_allocation_in_heading_shift].
#pragma once

#include "kinfuse/export.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

class Filter;

/// The capability: a filter whose heading convention the host can turn.
class KINFUSE_SDK_EXPORT HeadingShiftable {
 public:
  virtual ~HeadingShiftable();

  /// Turns the estimate about Earth +Y by psi, rad: E_q <- exp(psi e_Y) ⊗ E_q (conventions.md),
  /// together with every Earth-frame part of the filter's state (its Earth field B_E, means and
  /// references kept in E), and carries the covariance along; segment-frame quantities (S_omega,
  /// the gyro bias) are unchanged. estimate() is updated. Returns false (nothing changed) before
  /// initialise() or for a non-finite psi. No allocation, no I/O, no throw.
  virtual bool shift_heading(double psi) = 0;
};

/// The heading-shift capability of `filter`, or nullptr if it has none (dynamic_cast; call once).
KINFUSE_SDK_EXPORT HeadingShiftable* heading_shift(Filter& filter);

}  // namespace kinfuse
