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
#pragma once

#include <span>
#include <string>
#include <vector>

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

}  // namespace kinfuse
