// An optional Filter capability (SDK 2.2): smoothing, the estimate of a sample from the whole
// recording instead of from the samples up to it.
//
// A host that has the whole recording (offline analysis) or a window after each sample
// (fixed-lag) runs the filter forward as usual and a second, fresh instance of the same filter on
// the time-reversed recording, and fuses the two estimates sample by sample (two-filter
// smoothing: Fraser & Potter 1969; the forward estimate uses the past, the backward one the
// future). The time-reversed recording is the same samples in the opposite order, each with its
// gyroscope negated (the body turns the other way) and dt the positive spacing to the sample
// after it in the recording; accelerometer and magnetometer samples are unchanged, and so is the
// joint acceleration E_a1 handed on (eqs 8-11: the lever-arm terms are even in the rate and the
// angular acceleration keeps its sign). The backward pass starts at the last sample, in the
// forward pass's end state, and its first step is to the last sample but one. A filter whose
// forward step turns by the rate of the sample at the end of the interval turns, once
// continue_reversed() has made it a backward instance, by the rate of the previous backward
// sample (the sample at the later end of the interval), so that the two passes integrate the
// same rate over the same interval.
//
// A filter takes part by deriving from Smoothable besides Filter; the host finds the capability
// with smoothing() (a dynamic_cast, done once when a chain is built). A filter without it runs
// causal in a smoothed run (the host says so). Plugins built against an earlier SDK load
// unchanged and report "not supported".
//
// Frames: the orientation error is a rotation vector phi in the Earth frame E, as in
// orientation_correction.hpp: the true orientation is exp(phi) ⊗ E_q.
//
// Invariants every implementation keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/filter_checks.cpp, suite `filter/<name>`; filters without the capability
// skip these checks):
// - smoothing_covariance() is finite and symmetric positive semi-definite after initialise() and
//   every step, and never allocates [smoothing_covariance_stays_psd];
// - a fresh instance initialised with reversed_start(), continued with continue_reversed() and
//   stepped over the time-reversed samples (above) of a noiseless recording retraces the forward
//   estimates: with the gyroscope alone (accelerometer and magnetometer missing) to 0.01 rad at
//   every sample (to 1e-9 rad for a filter that integrates the measured rate, as vqf and mekf do;
//   model_ekf integrates its rate state by an Euler step from either end of the interval), with
//   every sensor to 0.05 rad (the corrections lag in either direction)
//   [reversed_pass_retraces_forward];
// - the two-filter fusion (fuse_two_filter()) of the forward and the backward pass of a random
//   motion with sensor noise and gyro bias is at least as close to the true orientation (rms over
//   the run) as the forward pass alone [smoothed_estimate_not_worse_than_causal];
// - reversed_start() before initialise() throws UsageError
//   [reversed_start_errors_are_sdk_errors].
#pragma once

#include "kinfuse/export.hpp"
#include "kinfuse/filter.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// The capability: a filter that can be run backward in time and fused with its forward run.
class KINFUSE_SDK_EXPORT Smoothable {
 public:
  virtual ~Smoothable();

  /// The covariance of the current estimate's orientation error as an Earth-frame rotation
  /// vector, rad^2, 3x3 symmetric PSD, for fusing it with an estimate of the same instant from
  /// the other direction. Unlike OrientationCorrectable::orientation_covariance(), a direction
  /// the filter treats as a fixed convention (the heading without a magnetometer) is given the
  /// variance its drift has accumulated since that convention was set (it grows with time), so
  /// that the direction nearer in time to its start weighs more. No allocation.
  virtual Mat3 smoothing_covariance() const = 0;

  /// The start of a time-reversed pass from the current state: a StillPeriod that, given to
  /// initialise() of a fresh instance with the same parameters, makes it continue from this
  /// instance's estimate backward in time (q0 = the current E_q; acc = gravity seen in the
  /// segment frame; mag = the Earth field B_E seen in the segment frame where the filter uses
  /// one; gyr = the gyro bias estimate negated, the bias of the negated gyroscope). Throws
  /// UsageError before initialise().
  virtual StillPeriod reversed_start() const = 0;

  /// Called on the fresh backward instance right after initialise(forward.reversed_start()):
  /// takes over from `forward` (an instance of the same plugin and parameters) the state a
  /// StillPeriod cannot carry (e.g. the gyro-bias covariance, disturbance references, the
  /// variances behind smoothing_covariance()), negated where time reversal flips a sign. E_q is
  /// not changed. Returns false (nothing changed) when `forward` is not the same plugin or
  /// either instance was not initialised. No allocation, no throw.
  virtual bool continue_reversed(const Filter& forward) = 0;
};

/// The smoothing capability of `filter`, or nullptr if it has none (dynamic_cast; call once).
KINFUSE_SDK_EXPORT Smoothable* smoothing(Filter& filter);

/// One orientation estimate with the covariance of its Earth-frame rotation-vector error.
struct OrientationEstimate {
  Quat q = Quat::Identity();       ///< E_q, unit
  Mat3 covariance = Mat3::Zero();  ///< rad^2, symmetric PSD (Smoothable::smoothing_covariance())
};

/// Two-filter fusion of two estimates of the same instant (e.g. the forward and the backward
/// pass): with phi = log(q_b ⊗ q_f*) (Earth frame, the shorter way round) and
/// K = P_f (P_f + P_b)^-1, the fused estimate is exp(K phi) ⊗ q_f with covariance
/// (I - K) P_f (symmetrised). A direction in which both covariances vanish (to 1e-12 rad^2) is
/// averaged half and half. Non-finite inputs on one side give the other side unchanged; both
/// non-finite give the forward one. No allocation, no throw.
KINFUSE_SDK_EXPORT OrientationEstimate fuse_two_filter(const OrientationEstimate& forward,
                                                       const OrientationEstimate& backward);

}  // namespace kinfuse
