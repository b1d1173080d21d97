// Filter health at engine level: what the chain does around every filter step
// so that one impossible sample cannot end a trial.
//  * Before the step, screen() makes every measurement vector beyond its physical range
//    (kinfuse/sensor_ranges.hpp) missing, as the filter treats NaN, and flags it kOutOfRange.
//  * After the step, check() looks at the posterior: a non-finite or non-unit quaternion, a
//    non-finite angular rate or covariance trace, or a covariance trace beyond kAbsurdTrace means
//    the filter has diverged. The segment then re-initialises from the next sample with a finite
//    accelerometer in range (its own start-up, eq 13, from that one sample), the steps in between
//    report the last good posterior, and every such step is flagged kReinitialised. The engine
//    asks for the same restart (request_restart()) when a segment's sensor comes back after a
//    silence its filter could only coast through.
// Neither allocates (the re-initialisation calls Filter::initialise, which is outside the step's
// no-allocation contract, but only runs after a divergence or such a silence).
#pragma once

#include <cstddef>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/sensor_ranges.hpp"

namespace kinfuse::core {

/// One segment's guard. Copyable, fixed size.
class FilterGuard {
 public:
  /// A covariance trace beyond this is a diverged filter (the shipped plugins stay far below it
  /// even at their widest allowed initial covariances; the campaign's diverged runs showed 1e62).
  static constexpr double kAbsurdTrace = 1e12;

  explicit FilterGuard(const SensorRanges& ranges = {}) : ranges_(ranges) {}

  /// Replaces each out-of-range vector of `in` by NaN; returns kOutOfRange if it did, else no
  /// flag. Counts the affected steps.
  FilterFlags screen(FilterInput& in);

  /// After `filter.step(in)` produced `est` (the chain's copy of the posterior): detects a
  /// diverged state, restarts the filter when a usable sample is there, and replaces `est` by
  /// the last good posterior while the filter is restarting. Adds `screened` (from screen()) to
  /// the flags. Returns true when the segment was affected (out of range or re-initialising).
  bool check(Filter& filter, SegmentEstimate& est, const FilterInput& in, FilterFlags screened);

  /// The Earth field E_B the chain's headings refer to (the `magnetometer: auto` reference):
  /// a filter that fuses a field then restarts with its heading turned into the chain's Earth
  /// frame (the horizontal part of its field onto that of `field_earth`) and `field_earth` as its
  /// Earth field, not in a frame of its own. NaN (the default): the filter's own eq 13.
  void set_earth_field(const Vec3& field_earth) { earth_field_ = field_earth; }

  /// Restarts the filter at the next check() as after a divergence (counted as one): for a
  /// segment whose sensor was silent long enough that its coasted orientation means nothing.
  void request_restart() {
    if (!restarting_) ++reinitialisations_;
    restarting_ = true;
  }

  /// True if `est` looks like a diverged filter (non-finite, non-unit quaternion, absurd trace).
  static bool diverged(const SegmentEstimate& est);

  /// Steps with a sample made missing by screen().
  std::size_t out_of_range_steps() const { return out_of_range_steps_; }
  /// Divergences detected (each one restarts the filter once).
  std::size_t reinitialisations() const { return reinitialisations_; }

 private:
  SensorRanges ranges_;
  Vec3 earth_field_{kMissing, kMissing, kMissing};
  SegmentEstimate last_good_;
  bool have_good_ = false;
  bool restarting_ = false;
  std::size_t out_of_range_steps_ = 0;
  std::size_t reinitialisations_ = 0;
};

struct ChainOutput;
struct RunSummary;

/// Counts, over a run, the steps and segments the guards touched (for RunSummary). Sized once;
/// add() does not allocate.
class HealthTally {
 public:
  explicit HealthTally(std::size_t segments) : touched_(segments, 0), restarting_(segments, 0) {}
  /// One step's output.
  void add(const ChainOutput& out);
  /// Writes the counts into the summary's health fields.
  void fill(RunSummary& summary) const;

 private:
  std::vector<unsigned char> touched_, restarting_;
  std::size_t out_of_range_samples_ = 0, reinitialised_samples_ = 0, reinitialisations_ = 0;
};

}  // namespace kinfuse::core
