// The SwitchingPolicy plugin kind: which segment is the root of the chain at each time step
// (paper section 2.4: the foot in stance, switched at the rear leg's toe-off).
//
// Lifecycle: the engine calls configure() once with the segments that may act as root, then
// update() once per time step, before any filter steps, from one thread. update() must not
// allocate. The policy must always name a valid root (the chain needs one), and say when its
// choice rests on no loaded foot at all. Concurrency: see plugin.hpp (distinct instances may run
// on different threads; one instance is used by one thread at a time; no mutable state shared
// across instances).
//
// Invariants every policy keeps, each enforced by the conformance check named in brackets
// (sdk/conformance/src/policy_checks.cpp, suite `switching_policy/<name>`), on a synthetic gait
// pattern run with both candidate orders and with known and unknown body weight:
// - RootDecision::root is always in [0, candidates.size()) (every check fails otherwise; the
//   engine treats anything else as an error naming the policy: Chain::step throws UsageError);
// - a policy that follows_load() names a loaded foot, without no_load, whenever a foot is loaded;
//   one that does not keeps one root throughout [names_a_loaded_foot_when_one_is_loaded];
// - `switched` is true exactly on the steps where the root changed, and the root does not change
//   during single support [holds_choice_during_single_support];
// - no_load is set whenever no candidate with a load sensor is loaded [flags_no_load_periods];
// - update() never allocates [no_heap_allocation_in_update];
// - parameter and configure() errors are kinfuse errors [errors_are_sdk_errors_with_messages].
//
// The optional capability ImuContactPolicy (SDK 2.2, below): a policy that also sees each
// candidate's IMU sample and may place the root's contact point and run it as a free base. The
// engine finds it with imu_contacts() (a dynamic_cast, once when the chain is built) and then
// calls update_contacts() instead of update(); policies built against SDK 2.0 or 2.1 load
// unchanged and are called as before. Its invariants, checked on analytic stance and swing
// patterns of the foot's angular rate and specific force (suite `switching_policy/<name>`;
// policies without the capability skip them):
// - with IMU samples only, a foot is in contact from its heel strike to its toe-off, each found
//   once per stride, and the root is a foot in contact whenever one is
//   [imu_contacts_follow_stance];
// - with no foot in contact (a flight phase) the decision is free_base with no_load, and the
//   root is a foot again at the next heel strike [imu_flight_is_free_base];
// - with loads on every candidate the decisions equal update()'s [imu_contacts_defer_to_loads];
// - update_contacts() never allocates [no_heap_allocation_in_update_contacts].
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kinfuse/types.hpp"

#include "kinfuse/plugin.hpp"

namespace kinfuse {

/// A policy's decision for one time step.
struct RootDecision {
  int root = 0;           ///< index into the candidates given to configure(), 0 <= root < count
  bool no_load = false;   ///< true when no candidate with a load sensor is loaded (flight phase,
                          ///< sensor dropout): the root then is a guess, flagged in the output
  bool switched = false;  ///< true on the step where the root changed
};

/// Chooses the root segment from the foot loading.
class KINFUSE_SDK_EXPORT SwitchingPolicy : public Plugin {
 public:
  /// This interface's plugin kind.
  static constexpr PluginKind kKind = PluginKind::kSwitchingPolicy;
  ~SwitchingPolicy() override;
  PluginKind kind() const final { return kKind; }

  /// Called once: the names of the segments that may act as root, in configuration order, and
  /// the body weight in N (NaN if unknown; the policy then estimates it, e.g. from the largest
  /// total load seen). Throws ParameterError if its parameters do not fit the candidates (e.g.
  /// a fixed root that is not among them).
  virtual void configure(const std::vector<std::string>& candidates, double body_weight_n) = 0;

  /// One time step: loads[i] is the vertical force on candidate i in N (NaN if it has no load
  /// sensor or the sample is missing). Returns the root for this step, an index into the
  /// candidates (an index out of range is a contract violation the engine reports as an error
  /// naming the policy). No allocation.
  virtual RootDecision update(double t, std::span<const double> loads) = 0;

  /// True (the default) when the root follows the foot loading. A policy that keeps one root
  /// whatever the loads (`fixed`, for chains without feet) returns false; the conformance suite
  /// then checks that its root never changes instead of checking that it follows the loaded foot.
  virtual bool follows_load() const { return true; }
};

/// One root candidate's IMU sample of one step, rotated into its segment frame (eqs 3-5); NaN
/// where the sample is missing.
struct CandidateMotion {
  Vec3 gyr{kMissing, kMissing, kMissing};  ///< S_omega, rad/s
  Vec3 acc{kMissing, kMissing, kMissing};  ///< S_a, specific force, m/s^2 (+9.81 up at rest, eq 6)
};

/// What ImuContactPolicy::update_contacts() decides for one step.
struct ContactDecision {
  RootDecision root;  ///< as update(); no_load: no candidate in contact (by load or by IMU)
  /// True when no candidate is in contact: the root's filter then runs as a free base (its entry
  /// acceleration unknown, a1_known = false) instead of assuming eq 27 at a foot in the air.
  bool free_base = false;
  /// The root's contact point on the sole, segment frame, m, in the convention of
  /// InsoleSample::cop (relative to the segment model's origin, e.g. the ankle centre of a foot):
  /// the engine hands it to the model as the centre of pressure of eq 28. NaN: the model's own
  /// (the insole's centre of pressure, else its default).
  Vec3 contact{kMissing, kMissing, kMissing};
};

/// One candidate's contact state after the last update_contacts(), with its latest gait events.
struct CandidateContact {
  bool in_contact = false;          ///< on the ground, heel strike to toe-off
  bool from_imu = false;            ///< decided from the IMU (false: from the load sensor)
  double heel_strike_t = kMissing;  ///< time of the latest heel strike, s (NaN: none yet); may
                                    ///< lie before the step that reports it (found afterwards)
  double toe_off_t = kMissing;      ///< time of the latest toe-off, s (NaN: none yet), likewise
};

/// The optional capability of a SwitchingPolicy that takes the candidates' IMU samples (SDK 2.2).
/// A policy takes part by deriving from ImuContactPolicy besides SwitchingPolicy.
class KINFUSE_SDK_EXPORT ImuContactPolicy {
 public:
  virtual ~ImuContactPolicy();

  /// Once, after configure(): has_load[i] != 0 when candidate i has a load sensor (insole) in
  /// this recording, has_imu[i] != 0 when it has an IMU. Throws ParameterError when the policy
  /// cannot work with what the recording has (naming the missing source).
  virtual void configure_sources(std::span<const std::uint8_t> has_load,
                                 std::span<const std::uint8_t> has_imu) = 0;

  /// One time step, called instead of update(): loads as for update() (N, NaN = none), motion[i]
  /// candidate i's IMU sample, dt the time since the previous step, s. No allocation.
  virtual ContactDecision update_contacts(double t, double dt, std::span<const double> loads,
                                          std::span<const CandidateMotion> motion) = 0;

  /// Candidate i's contact state after the last update_contacts() (0 <= i < candidates).
  virtual CandidateContact contact(std::size_t i) const = 0;
};

/// The IMU-contact capability of `policy`, or nullptr if it has none (dynamic_cast; call once).
KINFUSE_SDK_EXPORT ImuContactPolicy* imu_contacts(SwitchingPolicy& policy);

}  // namespace kinfuse
