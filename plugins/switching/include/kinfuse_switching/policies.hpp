// The in-tree SwitchingPolicy plugins (library `kinfuse_switching`): `toe_off` (the paper's
// rule, section 2.4), `max_load` and `fixed`.
//
// Common to all three (LoadMonitor):
// - A candidate is *loaded* with hysteresis on its vertical force F relative to the body weight
//   W: it becomes loaded when F > stance_on * W and unloaded when F < stance_off * W; in between
//   it keeps its state (so on the first step it is loaded iff F > stance_on * W). A NaN force (no
//   sensor, or a missing sample) counts as unloaded.
// - W is the body weight given to configure(); when that is NaN (or not > 0) it is estimated as
//   the running maximum of the total load (sum of the finite loads of one step) seen so far. The
//   recordings start with the subject standing still, so this is the body weight from the first
//   sample on; heel-strike peaks raise it by some 10-20 %, which only scales the small thresholds.
// - no_load is true on a step where no candidate is loaded, provided at least one candidate has
//   ever delivered a finite load (a chain without any load sensor, e.g. a pendulum with a fixed
//   root, is never flagged). The root is then kept.
// - switched is true on exactly the step where the root changed.
// update() allocates nothing: all state is sized in configure().
#pragma once

#include <span>
#include <string>
#include <vector>

#include "kinfuse/params.hpp"
#include "kinfuse/switching_policy.hpp"
#include "kinfuse_switching/foot_contact.hpp"

namespace kinfuse::switching {

/// Loaded / unloaded classification of each candidate with hysteresis, and the body weight.
class LoadMonitor {
 public:
  /// `stance_on` > `stance_off` >= 0, fractions of the body weight; throws ParameterError
  /// (naming `owner` and the key) otherwise.
  LoadMonitor(double stance_on, double stance_off, std::string owner);
  /// From the validated parameters `stance_on` and `stance_off`.
  LoadMonitor(const Params& params, std::string owner);
  /// The declarations of `stance_on` and `stance_off` (shared by the policies).
  static std::vector<ParamSpec> parameters();

  /// Sizes the state for `count` candidates; `body_weight_n` NaN = estimate it.
  void configure(std::size_t count, double body_weight_n);
  /// Updates the classification from one step's loads (N). Throws UsageError when the number of
  /// loads differs from the number of candidates.
  void update(std::span<const double> loads);

  /// True when candidate i is loaded after the last update().
  bool loaded(std::size_t i) const { return loaded_[i] != 0; }
  /// True when any candidate is loaded.
  bool any_loaded() const;
  /// True when no candidate is loaded although load sensors exist (see the file comment).
  bool no_load() const { return sensor_seen_ && !any_loaded(); }
  /// The load of candidate i at the last update(), N (NaN = none).
  double load(std::size_t i) const { return loads_[i]; }
  /// The loaded candidate with the largest load, or -1 when none is loaded. `except` (or -1) is
  /// skipped.
  int most_loaded(int except = -1) const;
  /// The body weight in use, N (given, or the running estimate; NaN before any load).
  double body_weight() const { return body_weight_; }
  /// Number of candidates.
  std::size_t size() const { return loaded_.size(); }

 private:
  double stance_on_;
  double stance_off_;
  std::string owner_;
  bool estimate_weight_ = true;
  bool sensor_seen_ = false;
  double body_weight_ = kMissing;
  std::vector<char> loaded_;
  std::vector<double> loads_;
};

/// Index of candidate `name`, or -1.
int find_candidate(const std::vector<std::string>& candidates, const std::string& name);

/// `toe_off`: the paper's rule (section 2.4). The root is the foot in stance; it moves to another
/// candidate only when the current root becomes unloaded (stance -> swing: the rear leg's
/// toe-off) while that other candidate is loaded (the front foot, already in stance since its
/// heel strike). If several are loaded, the most loaded one is taken. During single support the
/// root is loaded and never changes, so the front foot's heel-strike impact never enters the
/// root's estimate. If the root is unloaded and no other candidate is loaded (flight, dropout)
/// the root is kept and no_load is set; the first candidate loaded afterwards becomes the root.
class ToeOffPolicy final : public SwitchingPolicy {
 public:
  explicit ToeOffPolicy(const Params& params);
  /// Parameters: `stance_on` (fraction of W, default 0.05), `stance_off` (default 0.02),
  /// `initial_root` (candidate name or "most_loaded", default "most_loaded").
  static std::vector<ParamSpec> parameters();

  /// Throws ParameterError("initial_root") when it is neither "most_loaded" nor a candidate.
  void configure(const std::vector<std::string>& candidates, double body_weight_n) override;
  /// One step of the rule above. No allocation.
  RootDecision update(double t, std::span<const double> loads) override;

 private:
  LoadMonitor monitor_;
  std::string initial_root_;
  int initial_index_ = -1;  // -1 = the most loaded at the first step
  int root_ = 0;
  bool started_ = false;
};

/// `max_load`: the root is the most loaded candidate, with hysteresis: it moves to candidate k
/// only when k is loaded and F_k > F_root + hysteresis * W (a NaN root load counts as 0). The
/// first root is the most loaded candidate at the first step (candidate 0 if none is loaded).
class MaxLoadPolicy final : public SwitchingPolicy {
 public:
  explicit MaxLoadPolicy(const Params& params);
  /// Parameters: `hysteresis` (fraction of W, default 0.1), `stance_on`, `stance_off` (as for
  /// toe_off: they define "loaded" for no_load and for the candidates that may take over).
  static std::vector<ParamSpec> parameters();

  void configure(const std::vector<std::string>& candidates, double body_weight_n) override;
  /// One step of the rule above. No allocation.
  RootDecision update(double t, std::span<const double> loads) override;

 private:
  LoadMonitor monitor_;
  double hysteresis_;
  int root_ = 0;
  bool started_ = false;
};

/// `fixed`: always the candidate named `root`, or the only candidate when `root` is empty (a
/// pendulum's pivot segment, a single segment, a test). no_load is still reported from the loads
/// (see the file comment); the root never switches.
class FixedPolicy final : public SwitchingPolicy {
 public:
  explicit FixedPolicy(const Params& params);
  /// Parameters: `root` (string; empty: the only candidate), `stance_on`, `stance_off` (for no_load
  /// only).
  static std::vector<ParamSpec> parameters();

  /// Throws ParameterError("root") when `root` is not among the candidates.
  void configure(const std::vector<std::string>& candidates, double body_weight_n) override;
  /// Always the configured root. No allocation.
  RootDecision update(double t, std::span<const double> loads) override;
  /// False: the root is the configured one whatever the loads.
  bool follows_load() const override { return false; }

 private:
  LoadMonitor monitor_;
  std::string root_name_;
  int root_ = -1;
};

/// `imu_stance`: the paper's rule (toe_off) on contacts that come from the insoles where the
/// recording has them and from the foot IMUs where it does not (FootContactDetector): the root
/// is a foot in contact; it moves to another foot in contact when the root leaves the ground (its
/// toe-off). With every candidate's insole in the recording (and `insoles: use`) the decisions
/// are exactly toe_off's, and the contact point is the insole's centre of pressure. A candidate
/// without insole data is in contact by its IMU, and as root its contact point rolls from
/// `heel_point` to `ball_point` (foot_contact.hpp). With no candidate in contact (a flight phase
/// of running or jumping) the root is kept as a free base (a1 unknown) with no_load set; the
/// first candidate in contact afterwards becomes the root. Without IMU samples (update() alone)
/// it is toe_off.
class ImuStancePolicy final : public SwitchingPolicy, public ImuContactPolicy {
 public:
  explicit ImuStancePolicy(const Params& params);
  /// Parameters: toe_off's (`stance_on`, `stance_off`, `initial_root`), `insoles` (use |
  /// ignore: contacts from the IMUs even where an insole is recorded), and the detector's
  /// (foot_contact_parameters()).
  static std::vector<ParamSpec> parameters();

  void configure(const std::vector<std::string>& candidates, double body_weight_n) override;
  /// toe_off's rule on the loads. No allocation.
  RootDecision update(double t, std::span<const double> loads) override;

  /// Throws ParameterError naming the candidate when one has neither insole data nor an IMU.
  void configure_sources(std::span<const std::uint8_t> has_load,
                         std::span<const std::uint8_t> has_imu) override;
  /// The rule above on the loads and the IMU samples. No allocation.
  ContactDecision update_contacts(double t, double dt, std::span<const double> loads,
                                  std::span<const CandidateMotion> motion) override;
  CandidateContact contact(std::size_t i) const override;

 private:
  ToeOffPolicy toe_off_;
  LoadMonitor monitor_;
  FootContactSettings settings_;
  bool ignore_insoles_ = false;
  std::vector<std::string> candidates_;
  std::string initial_root_;
  std::vector<std::uint8_t> by_load_;  // per candidate: contact from its load (else its IMU)
  std::vector<FootContactDetector> detectors_;
  std::vector<std::uint8_t> in_contact_;
  bool all_by_load_ = true;
  int root_ = 0;
  bool started_ = false;
};

}  // namespace kinfuse::switching
