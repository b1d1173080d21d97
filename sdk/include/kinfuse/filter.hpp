// The Filter plugin kind: one segment's orientation estimator (paper section 2.3).
//
// Lifecycle and threading: the engine creates one Filter per segment, calls initialise() once with
// the still period at the start of the recording (eqs 12-13), then step() once per sample, in
// chain order, always from the same thread. step() runs on the hot path: it must not allocate,
// do I/O or throw for bad measurement values (NaN or infinite inputs are rejected inside the step
// and reported in the diagnostics; they never reach the state). estimate() and covariance() may be
// called between steps. A filter never sees the Earth-frame data of other segments except the
// incoming joint acceleration a1 it is handed. Concurrency: see plugin.hpp (distinct instances
// may run on different threads; one instance is used by one thread at a time; no mutable state
// shared across instances).
//
// Invariants every filter keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/filter_checks.cpp, suite `filter/<name>`):
// - after initialise(), E_q maps the still accelerometer mean onto Earth +Y (eq 13) and, for a
//   filter that uses the magnetometer, the still field into the Earth X-Y plane with X > 0 and
//   earth_field() = q(0) S_B(0) q(0)* (eq 12); StillPeriod::q0, when set, is taken as it is
//   [startup_consistent_with_gravity_and_field];
// - SegmentEstimate::q is a unit quaternion after every step: | |q| - 1 | < 1e-6 over 200 s of
//   fast random motion [quaternion_stays_unit];
// - covariance() is square, finite, symmetric to 1e-9 of its largest entry, with a non-negative
//   diagonal; it may be empty (0 x 0) for a filter without one
//   [covariance_stays_symmetric_and_finite];
// - a dt that is not positive and finite changes nothing and sets FilterFlag::kBadTimeStep;
//   time steps from 1 to 40 ms are handled [varying_time_steps_handled];
// - NaN or infinite samples set their kXMissing flag and never make the state, the estimate or
//   the covariance non-finite [missing_measurements_do_not_poison_state];
// - determinism: two instances given the same parameters and inputs give bit-identical
//   estimates, and initialise() again restarts the filter exactly [same_input_gives_same_output];
//   the same holds when two instances run on two threads at once
//   [concurrent_instances_match_sequential];
// - step(), estimate() and covariance() never allocate once initialise() has run (new, malloc
//   and the rest alike: see the end of this file) [no_heap_allocation_in_step];
// - step() before initialise() throws UsageError; initialise() without a finite accelerometer
//   mean throws DataError [errors_are_sdk_errors_with_messages].
//
// Optional capability (SDK 1.1): a filter that also derives from OrientationCorrectable
// (orientation_correction.hpp) takes orientation pseudo-measurements from the host, e.g. the
// heading corrections of kinematic joint constraints; its own checks are listed there.
// Optional capability (SDK 1.2): a filter that also derives from HeadingShiftable
// (heading_shift.hpp) lets the host turn its heading convention without information, the
// chain's heading gauge for runs without an absolute heading; its checks are listed there.
// Optional capability (SDK 2.2): a filter that also derives from Smoothable (smoothing.hpp) can
// run backward in time on the reversed recording, so that a host with the whole recording (or a
// window after each sample) fuses a forward and a backward pass; its checks are listed there.
#pragma once

#include <cstdint>
#include <optional>

#include "kinfuse/plugin.hpp"
#include "kinfuse/types.hpp"

namespace kinfuse {

/// The still period at the start of a recording, averaged, in the segment frame.
struct StillPeriod {
  Vec3 acc{kMissing, kMissing, kMissing};  ///< mean specific force S_a(0), m/s^2 (points up)
  Vec3 mag{kMissing, kMissing, kMissing};  ///< mean field S_B(0); NaN if there is no magnetometer
  Vec3 gyr{0.0, 0.0, 0.0};                 ///< mean angular rate, rad/s (the gyro bias at rest)
  double duration = 0.0;                   ///< length of the still period, s
  /// If set, the initial orientation E_q(0) to use instead of eq 13 (for instance one common
  /// heading for the whole chain); the Earth field is then B_E = q(0) S_B(0) q(0)* (eq 12).
  std::optional<Quat> q0;
};

/// One step's input, everything in the segment frame S except a1 (Earth frame E).
struct FilterInput {
  double dt = kMissing;  ///< time since the previous step, s (> 0); NaN until set (kBadTimeStep)
  Vec3 gyr{kMissing, kMissing, kMissing};  ///< S_omega (eq 3), rad/s; NaN = missing
  Vec3 acc{kMissing, kMissing, kMissing};  ///< S_a, specific force (eq 4), m/s^2; NaN = missing
  Vec3 mag{kMissing, kMissing, kMissing};  ///< S_B (eq 5); NaN = missing
  Vec3 a1_earth{0.0, 0.0, 0.0};  ///< E_a1: acceleration of the entry point (previous joint
                                 ///< centre, or the root's contact point: zero, eq 27), m/s^2
  bool a1_known = true;          ///< false for a free base (no contact point): the filter then
                                 ///< treats a1 as unknown (see each plugin's documentation)
  Vec3 r1{0.0, 0.0, 0.0};        ///< S_r1: entry point to IMU, m (eq 2; eq 28 for a foot root)
};

/// One condition a filter reports about its last step (a bit of FilterFlags).
enum class FilterFlag : std::uint32_t {
  kGyrMissing = 1u << 0,     ///< the gyroscope sample was NaN/infinite: prediction only
  kAccMissing = 1u << 1,     ///< the accelerometer sample was NaN/infinite: not used
  kMagMissing = 1u << 2,     ///< the magnetometer sample was NaN/infinite (or absent): not used
  kAccRejected = 1u << 3,    ///< the accelerometer innovation failed the plugin's gate
  kMagRejected = 1u << 4,    ///< the magnetometer innovation failed the plugin's gate
  kBadTimeStep = 1u << 5,    ///< dt was not positive and finite: the step did nothing
  kOutOfRange = 1u << 6,     ///< a sample lay outside its declared physical range:
                             ///< treated as missing, like NaN
  kReinitialised = 1u << 7,  ///< the state had become non-finite or absurd and was restarted
                             ///< from the current samples
  kMagDisturbed = 1u << 8,   ///< the field failed the plugin's disturbance test (norm, dip):
                             ///< heading not corrected from the magnetometer in this step
  kAtRest = 1u << 9,         ///< rest was detected: the gyroscope bias is being estimated
};

/// A set of FilterFlag values (FilterDiagnostics::flags).
class FilterFlags {
 public:
  constexpr FilterFlags() = default;
  /// The set holding `f` alone.
  constexpr FilterFlags(FilterFlag f) : bits_(static_cast<std::uint32_t>(f)) {}  // NOLINT
  /// True when `f` is in the set.
  constexpr bool has(FilterFlag f) const { return (bits_ & static_cast<std::uint32_t>(f)) != 0; }
  /// True when every flag of `other` is in the set.
  constexpr bool contains(FilterFlags other) const { return (bits_ & other.bits_) == other.bits_; }
  /// True when the set is not empty.
  constexpr bool any() const { return bits_ != 0; }
  /// Adds the flags of `other`.
  constexpr FilterFlags& operator|=(FilterFlags other) {
    bits_ |= other.bits_;
    return *this;
  }
  /// Removes the flags of `other`.
  constexpr FilterFlags& operator-=(FilterFlags other) {
    bits_ &= ~other.bits_;
    return *this;
  }
  /// The union of two sets.
  friend constexpr FilterFlags operator|(FilterFlags a, FilterFlags b) { return a |= b; }
  /// The flags common to both sets.
  friend constexpr FilterFlags operator&(FilterFlags a, FilterFlags b) {
    return FilterFlags::from_bits(a.bits_ & b.bits_);
  }
  friend constexpr bool operator==(FilterFlags, FilterFlags) = default;
  /// The raw bits (the values of FilterFlag), for writing to files.
  constexpr std::uint32_t bits() const { return bits_; }
  /// The set whose raw bits are `bits`.
  static constexpr FilterFlags from_bits(std::uint32_t bits) {
    FilterFlags f;
    f.bits_ = bits;
    return f;
  }

 private:
  std::uint32_t bits_ = 0;
};

/// The union of two flags.
constexpr FilterFlags operator|(FilterFlag a, FilterFlag b) {
  return FilterFlags(a) | b;
}

/// What a filter says about its last step.
struct FilterDiagnostics {
  double innovation_norm = 0.0;   ///< |z - h(x-)| of the measurements used in the last update
  double covariance_trace = 0.0;  ///< trace of the state covariance P after the update
  FilterFlags flags;              ///< what happened in the last step
};

/// A segment's posterior after one step.
struct SegmentEstimate {
  Quat q = Quat::Identity();           ///< E_q: segment frame to Earth frame
  Vec3 omega = Vec3::Zero();           ///< S_omega, rad/s
  Vec3 omega_dot = Vec3::Zero();       ///< S_omega_dot, rad/s^2
  Vec3 specific_force = Vec3::Zero();  ///< S_a handed on in eq 8 (the accelerometer sample, or the
                                       ///< modelled one where the sample was missing), m/s^2
  FilterDiagnostics diagnostics;       ///< see FilterDiagnostics
};

/// One segment's orientation estimator.
class KINFUSE_SDK_EXPORT Filter : public Plugin {
 public:
  /// This interface's plugin kind.
  static constexpr PluginKind kKind = PluginKind::kFilter;
  ~Filter() override;
  PluginKind kind() const final { return kKind; }

  /// Start-up (eqs 12-13): sets E_q(0) from the still period (or uses still.q0) and fixes the
  /// Earth field B_E. Called once before the first step; calling it again restarts the filter.
  /// Throws DataError if the still period is unusable (no finite accelerometer mean).
  virtual void initialise(const StillPeriod& still) = 0;

  /// One sample: predicts over in.dt and updates with the measurements present. No allocation,
  /// no I/O. Throws UsageError only if called before initialise().
  virtual const SegmentEstimate& step(const FilterInput& in) = 0;

  /// The latest posterior (the start-up state right after initialise()).
  virtual const SegmentEstimate& estimate() const = 0;

  /// The state covariance P: square n x n, column-major, symmetric, finite (see the invariants
  /// above). Its size and state order are the plugin's own and are documented in the plugin's
  /// header (e.g. model_ekf: the 18 states of eq 16 in the order [omega, omega_dot, q, q_dot,
  /// q_ddot]); a host must not assume any order. The conformance suite assumes none either: it
  /// checks only shape, finiteness, symmetry and the sign of the diagonal, and accepts 0 x 0. A
  /// view of the filter's own storage, valid until the next step() or initialise().
  virtual Eigen::Map<const Eigen::MatrixXd> covariance() const = 0;

  /// The Earth-frame field B_E fixed at start-up (eq 12); NaN if the filter uses none.
  virtual Vec3 earth_field() const = 0;

  /// True when the filter reads the magnetometer at all.
  virtual bool uses_magnetometer() const = 0;
};

}  // namespace kinfuse

// The Filter contract, continued (kept here, after the declarations): two more invariants, each
// enforced by the conformance check in brackets, and what the contract means where it could be
// read two ways.
// - dt is honoured: the same motion sampled at 100 Hz and at 250 Hz gives orientations within
//   3 degrees of each other at the instants both rates share (a filter integrating a fixed step
//   instead of in.dt fails) [same_motion_at_two_rates_agrees];
// - a zero accelerometer sample (below) never makes the state non-finite, and the tilt
//   recovers after it [zero_accelerometer_does_not_poison_state].
//
// What the contract means where it could be read two ways:
// - "Never allocate" means no heap allocation of any kind once initialise() has run: not
//   operator new, and not malloc, calloc, realloc, posix_memalign or aligned_alloc either (the
//   conformance runner counts all of them). Eigen's dynamic-size types (MatrixXd, VectorXd,
//   a resize() that changes the size) allocate through malloc: use fixed-size types, or size
//   dynamic ones once in the constructor or initialise() and never change their size in step().
// - A zero accelerometer sample (|acc| = 0, or below 1e-6 m/s^2: free fall, or a sensor reading
//   zeros) is finite but has no direction: a filter using only its direction must not divide by
//   its norm, does not use it and sets kAccMissing as for NaN; one whose model predicts it (eq 4:
//   free fall is a valid zero) may use it (kAccRejected if its gate refuses it). State: finite.
// - SegmentEstimate::omega_dot for a filter without an angular-acceleration state: the time
//   derivative of its own rate estimate (a finite difference over in.dt, smoothed as the filter
//   sees fit), or zero where it has none yet (the first step, after a missing gyroscope sample).
//   Never NaN: the chain uses it in eqs 8-9 (the lever-arm terms of the next joint's
//   acceleration), where zero is the neutral value.
// - SegmentEstimate::specific_force on a free base (FilterInput::a1_known false) without a
//   usable accelerometer sample: the filter's model of the sample where it has one (eq 4);
//   without one (a1 unknown, so eq 4 cannot be evaluated), gravity alone seen in the segment
//   frame, rotate_inverse(q, -gravity_earth()): the still assumption. Never NaN.
// - covariance() of a filter without a covariance is the empty map
//   Eigen::Map<const Eigen::MatrixXd>(nullptr, 0, 0): a 0 x 0 map may have a null data pointer,
//   so a host reads data() only when size() > 0.
// - uses_magnetometer() says whether the filter reads FilterInput::mag at all; it is fixed for
//   the object's lifetime (its parameters). The topology's `magnetometer:` key is applied by the
//   engine on top of it: with `off` (after start-up) and with `auto` (while the field disagrees
//   with the trusted segments') the engine hands the filter NaN for mag, which the filter must
//   treat as missing (kMagMissing) like any absent sample; it is never asked to switch itself.
//   A filter whose uses_magnetometer() is false ignores FilterInput::mag and StillPeriod::mag.
