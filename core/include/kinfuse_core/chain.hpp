// The kinematic-chain engine (paper sections 2.3-2.4, method notes section 4).
//
// A Chain is a tree of segments joined at joints, each with its own Filter and SegmentModel
// plugin. At every time step the SwitchingPolicy names the root; the engine walks the tree
// outward from it, handing each segment the acceleration of its entry joint centre computed from
// the previous segment's posterior (eqs 8-11), and steps that segment's filter:
//  * the root with a contact point (foot in stance, pendulum pivot) gets E_a1 = 0 (eq 27) and
//    r1 = the model's contact lever arm (eq 28: the insole centre of pressure for a foot);
//  * a free-base root (its model has no contact) runs with a1_known = false: its filter treats
//    the entry acceleration as unknown, and the chain continues from its estimate;
//  * every other segment gets E_a1 = E_a2 of its parent for the shared joint (eqs 8-10, 9 with
//    the parent's own q) and r1 from its model's lever arms for the pass entry -> exit; walking
//    distal-to-proximal swaps r1/r2 automatically (SegmentModel::lever_arms). A segment with
//    several children hands each child its own a2, each with the lever arm to that child's joint.
// Walk orders are precomputed per root candidate when the chain is built: step() allocates
// nothing and does no I/O.
//
// Inputs per step come from a kinfuse::Frame laid out by the source's RecordingLayout: IMU
// samples are rotated by q_SI (eqs 3-5) into the segment frame. Missing values (NaN) go to the
// filter as NaN (the filter rejects them and flags it). A repeated sample (`imu_new` = 0,
// ImuSample::fresh = false) is passed through unchanged, as if it were new: the engine does not
// hold the filter back, so a sample-and-hold source is filtered at the row rate.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "kinfuse/filter.hpp"
#include "kinfuse/segment_model.hpp"
#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/switching_policy.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core {

/// Per joint: what its kinematic constraint did in the last step (docs/joint_constraints.md).
struct JointConstraintDiagnostics {
  bool active = false;            ///< the joint has a hinge constraint
  double residual = kMissing;     ///< angle between the hinge axis seen from either segment
                                  ///< (Earth frame), before this step's correction, rad
  double heading_residual = 0.0;  ///< their heading offset about Earth Y, rad (0 if unused)
  double excitation = 0.0;        ///< rms flexion rate about the axis, rad/s
  double weight = 0.0;            ///< excitation weight of this step's correction, 0..1
  bool flagged = false;           ///< rms residual above residual_flag: the axis is suspect
};

/// What one chain step produced. Sized when the chain is built; refilled in place by step().
struct ChainOutput {
  double t = 0.0;                         ///< time of the frame, s
  std::vector<SegmentEstimate> segments;  ///< per segment (configuration order): posterior
  std::vector<Vec3> a1_earth;  ///< per segment: E_a1 it received this step (eq 10; 0 = eq 27)
  std::vector<std::uint8_t> a1_known;  ///< per segment: 1 unless it was a free-base root
  std::vector<Vec3> r1;                ///< per segment: S_r1 it received (eq 2 / eq 28), m
  std::vector<Vec3> joint_angles;      ///< per joint: [flexion, adduction, rotation], clinical, rad
  std::vector<JointConstraintDiagnostics> constraints;  ///< per joint (inactive: no constraint)
  /// per segment: 1 when its magnetometer was handed to the filter this step (`use`: always;
  /// `off`: never; `auto`: the engine's field test, docs/joint_constraints.md section 3)
  std::vector<std::uint8_t> mag_used;
  int root = 0;                ///< segment index of the root in use
  std::string_view root_name;  ///< its name (points into the Chain: valid while it lives)
  bool no_load = false;        ///< no loaded foot: the root is the policy's guess
  bool switched = false;       ///< the root changed at this step
  /// per root candidate, when the switching policy finds contacts from the IMUs (SDK
  /// ImuContactPolicy; empty otherwise): in contact, and the latest heel strike and toe-off
  std::vector<CandidateContact> contacts;
};

/// Averages the first samples of each segment's IMU, rotated into the segment frame, into a
/// kinfuse::StillPeriod (eqs 12-13). NaN samples are skipped per vector.
class StillAccumulator {
 public:
  StillAccumulator() = default;
  /// `imu_index[s]` = index into Frame::imus of segment s; `q_si[s]` = its IMU-to-segment
  /// rotation.
  StillAccumulator(std::vector<int> imu_index, std::vector<Quat> q_si);
  /// Adds one frame.
  void add(const Frame& frame);
  /// Number of frames added.
  std::size_t frames() const { return frames_; }
  /// Time of the first and the last frame added, s.
  double first_time() const { return t_first_; }
  double last_time() const { return t_last_; }
  /// The mean sample spacing, s (NaN with fewer than two frames).
  double mean_dt() const;
  /// The averaged still period of every segment (acc, mag, gyr means; duration).
  std::vector<StillPeriod> result() const;

 private:
  struct Sums {
    Vec3 acc = Vec3::Zero(), mag = Vec3::Zero(), gyr = Vec3::Zero();
    int n_acc = 0, n_mag = 0, n_gyr = 0;
  };
  std::vector<int> imu_index_;
  std::vector<Quat> q_si_;
  std::vector<Sums> sums_;
  std::size_t frames_ = 0;
  double t_first_ = kMissing, t_last_ = kMissing;
};

/// The engine. Build it once per run; not copyable; step() from one thread.
class Chain {
 public:
  /// Builds the chain: creates every segment's model and filter and the switching policy through
  /// `loader` (validating their parameters: ParameterError names the segment and key), resolves
  /// joint centres to model point indices (DataError naming the joint and segment, with its
  /// file:line, when a model lacks the point), checks every IMU/insole source against `layout`
  /// (check_layout), and precomputes one walk order per root candidate. `topology` must have
  /// passed check_topology() (assemble_topology() does it). Reads no data.
  Chain(const Topology& topology, const RecordingLayout& layout, PluginLoader& loader,
        std::string_view recording_name = "recording");
  ~Chain();
  Chain(const Chain&) = delete;
  Chain& operator=(const Chain&) = delete;
  Chain(Chain&&) noexcept;
  Chain& operator=(Chain&&) noexcept;

  /// Number of segments / joints / root candidates.
  std::size_t segment_count() const;
  std::size_t joint_count() const;
  std::size_t root_candidate_count() const;
  /// Names, in configuration order.
  const std::string& segment_name(std::size_t s) const;
  const std::string& joint_name(std::size_t j) const;
  /// Segment indices of a joint's ends.
  std::size_t joint_proximal(std::size_t j) const;
  std::size_t joint_distal(std::size_t j) const;
  /// Segment index of root candidate c (order of the candidates given to the policy).
  std::size_t root_candidate(std::size_t c) const;
  /// Index of a segment / joint by name, -1 if absent.
  int find_segment(std::string_view name) const;
  int find_joint(std::string_view name) const;
  /// The topology the chain was built from.
  const Topology& topology() const;
  /// The segment order of the walk from root candidate c (root first, parents before children).
  std::vector<std::size_t> walk_order(std::size_t c) const;

  /// True when any joint has a constraint (`constraint:` other than none).
  bool has_constraints() const;

  /// What the chain falls back to for want of data, one line each (empty when nothing): a
  /// switching policy that follows the foot loading with no root candidate fed by insole data
  /// keeps its first root on every sample, and says so here; a policy with IMU contacts says
  /// which candidates' contacts come from insoles and which from IMUs.
  std::vector<std::string> fallback_notes() const;
  /// The root candidates (indices into the candidates) whose contacts the switching policy
  /// finds from their IMUs (ChainOutput::contacts); empty without that capability.
  std::vector<std::size_t> imu_contact_candidates() const;

  /// Access to the plugins (for tests and diagnostics).
  Filter& filter(std::size_t s);
  const SegmentModel& model(std::size_t s) const;

  /// A still-period accumulator matching this chain's IMU mapping and q_SI.
  StillAccumulator make_still_accumulator() const;

  /// Start-up (eqs 12-13): initialises every filter from its segment's still period (segment
  /// frame, configuration order), applying the topology's heading policy (HeadingPolicy; common
  /// sets StillPeriod::q0, except when every period already has one: a time-reversed pass
  /// started from a forward pass's end). `t_previous` is the time taken as "the step before the
  /// first frame" (the first step's dt = t_first - t_previous). Throws DataError naming the segment
  /// if a still period is unusable.
  void initialise(const std::vector<StillPeriod>& still, double t_previous);
  /// True once initialise() has run.
  bool initialised() const;

  /// One time step for `frame` (laid out as the RecordingLayout given at build): switching
  /// policy, walk, filters, joint angles. No allocation, no I/O. Throws UsageError before
  /// initialise() and DataError if the time does not increase (naming both times). A root from
  /// the switching policy that is not a candidate index is a UsageError naming the policy, the
  /// root it returned, the time and the candidates (it is never clamped to a valid root).
  const ChainOutput& step(const Frame& frame);
  /// The latest output.
  const ChainOutput& output() const;
  /// Recomputes out.joint_angles from out.segments[].q as step() does (clinical angles with the
  /// joints' sign conventions), e.g. after the orientations were replaced by smoothed ones.
  /// `out` must be sized like output(). No allocation.
  void update_joint_angles(ChainOutput& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Receives the output of every step of a run (writers, collectors, compare).
class OutputSink {
 public:
  virtual ~OutputSink();
  /// Before the first output: the chain (for names) and the recording's layout.
  virtual void begin(const Chain& chain) { (void)chain; }
  /// One output, in time order.
  virtual void write(const ChainOutput& output) = 0;
  /// After the last output of a successful run (writers commit their files here).
  virtual void finish() {}
};

/// An OutputSink calling a function per output.
class FunctionSink : public OutputSink {
 public:
  explicit FunctionSink(std::function<void(const ChainOutput&)> fn) : fn_(std::move(fn)) {}
  void write(const ChainOutput& output) override { fn_(output); }

 private:
  std::function<void(const ChainOutput&)> fn_;
};

/// Fans one output out to several sinks.
class MultiSink : public OutputSink {
 public:
  /// Adds a sink (not owned; must outlive the run).
  void add(OutputSink& sink) { sinks_.push_back(&sink); }
  void begin(const Chain& chain) override;
  void write(const ChainOutput& output) override;
  void finish() override;

 private:
  std::vector<OutputSink*> sinks_;
};

/// What a run did.
struct RunSummary {
  std::size_t samples = 0;                ///< frames stepped
  double duration_s = 0.0;                ///< recording time covered, last t - first t, s
  std::size_t root_switches = 0;          ///< steps with ChainOutput::switched
  std::size_t no_load_samples = 0;        ///< steps with ChainOutput::no_load
  std::size_t still_frames = 0;           ///< frames averaged for start-up
  double wall_s = 0.0;                    ///< wall time of the run (reading + stepping + sinks), s
  double step_wall_s = 0.0;               ///< wall time inside Chain::step only, s
  double realtime_factor = 0.0;           ///< duration_s / wall_s
  std::size_t out_of_range_samples = 0;   ///< steps with a sample beyond its range (kOutOfRange)
  std::size_t reinitialised_samples = 0;  ///< steps with a filter restarting (kReinitialised)
  std::size_t reinitialisations = 0;      ///< filter divergences, each restarted once
  std::size_t affected_segments = 0;      ///< segments with either flag at least once
};

/// Options of run_recording().
struct RunOptions {
  /// Called now and then with the recording time reached and the frames done (progress bars);
  /// may be empty.
  std::function<void(double t, std::size_t frames)> progress;
  /// Frames between progress calls.
  std::size_t progress_every = 2000;
};

/// Runs an opened driver to its end through `chain`: buffers the first still_seconds of frames
/// (Topology::startup), averages them (StillAccumulator), initialises the chain (first dt = the
/// mean still spacing), then steps every frame, the buffered still frames included, handing each
/// output to `sink`. The driver must have been opened and the chain built for its layout.
/// Calls sink.finish() only on success; any error (DataError from the driver or the chain)
/// propagates with sink.finish() not called. A recording shorter than the still period is
/// started up from all its frames; an empty one is a DataError.
RunSummary run_recording(Chain& chain, SensorDriver& driver, OutputSink& sink,
                         const RunOptions& options = {});

}  // namespace kinfuse::core
