// Gait events from the instrumented insoles: heel strike (a foot becomes loaded) and toe-off (it
// becomes unloaded), detected with the same hysteresis on the vertical force as the switching
// policies use to choose the root (paper section 2.4; plugins/switching LoadMonitor): a foot
// becomes loaded when F > stance_on * W and unloaded when F < stance_off * W, W the body weight
// (mass * 9.81 from the recording description, else the running maximum of the total load). A
// NaN force (no sample, or `nan` while unloaded) counts as unloaded. The thresholds come from
// the run's `switching.params` (defaults 0.05 and 0.02 of W, those of the in-tree policies).
//
// The core includes no plugin: the rule is re-implemented here, on the same parameters.
//
// Without insoles, a switching policy that finds the contacts from the foot IMUs (SDK
// ImuContactPolicy, e.g. imu_stance) reports each foot's heel strikes and toe-offs in
// ChainOutput::contacts; the detector takes them from the chain's outputs (write()), for the
// feet feet_of(chain, layout) lists with `insole` empty. Those events may be placed up to a
// few tenths of a second before the output that reports them (found once the rocker is past).
// docs/evaluation.md ("Gait events") describes the CSV and the gait parameters.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "kinfuse/sensor_driver.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core::events {

/// Heel strike (unloaded -> loaded) or toe-off (loaded -> unloaded).
enum class GaitEventKind { kHeelStrike, kToeOff };

/// "heel_strike" / "toe_off".
const char* to_string(GaitEventKind kind);

/// One foot with an insole (the segment it loads and the insole source), or one whose contacts
/// the chain finds from its IMU (`insole` empty, `candidate` its root-candidate index).
struct FootSource {
  std::string segment;   ///< segment name (r_foot)
  std::string insole;    ///< insole source (r_insole); empty: events from the IMU
  int insole_index = 0;  ///< into Frame::insoles
  int side = 0;          ///< +1 right, -1 left, 0 unknown (from the segment's name)
  int candidate = -1;    ///< root-candidate index for IMU events (ChainOutput::contacts), else -1
};

/// One event: time of the first frame in the new state.
struct GaitEvent {
  double t = 0.0;        ///< s, recording clock
  std::size_t foot = 0;  ///< index into the detector's feet
  GaitEventKind kind = GaitEventKind::kHeelStrike;
};

/// The load thresholds, fractions of the body weight, and the body weight (NaN = estimate).
struct EventThresholds {
  double stance_on = 0.05;
  double stance_off = 0.02;
  double body_weight_n = kMissing;
};

/// Side of a segment or joint from its name: "r_..." / "...right..." = +1, "l_..." / "...left..."
/// = -1, else 0.
int side_of_name(std::string_view name);

/// The thresholds of a topology: `switching.params.stance_on` / `stance_off` if given (throws
/// DataError naming the entry if not a number), the body weight from the description.
EventThresholds thresholds_of(const Topology& topology);

/// The segments with an insole that the layout has, in configuration order.
std::vector<FootSource> feet_of(const Topology& topology, const RecordingLayout& layout);

/// feet_of(chain.topology(), layout), then the root candidates whose contacts the chain's
/// switching policy finds from their IMUs (Chain::imu_contact_candidates()).
std::vector<FootSource> feet_of(const Chain& chain, const RecordingLayout& layout);

/// Detects events frame by frame (time order), and from the chain's outputs for IMU feet.
/// Memory: the events found (a few per stride).
class GaitEventDetector final : public OutputSink {
 public:
  GaitEventDetector() = default;
  GaitEventDetector(std::vector<FootSource> feet, EventThresholds thresholds);
  /// One frame; appends any insole events of this frame to events().
  void add(const Frame& frame);
  /// One chain output: the IMU feet's new heel strikes and toe-offs (ChainOutput::contacts),
  /// inserted in time order.
  void write(const ChainOutput& output) override;
  const std::vector<FootSource>& feet() const { return feet_; }
  const std::vector<GaitEvent>& events() const { return events_; }
  /// True when foot i is loaded after the last frame.
  bool loaded(std::size_t i) const { return loaded_[i] != 0; }
  /// The body weight in use, N (NaN before any load).
  double body_weight() const { return weight_; }
  /// Frames seen, time of the first and the last.
  std::size_t frames() const { return frames_; }
  double first_time() const { return t_first_; }
  double last_time() const { return t_last_; }

 private:
  std::vector<FootSource> feet_;
  EventThresholds th_;
  bool estimate_weight_ = true;
  double weight_ = kMissing;
  std::vector<char> loaded_;
  std::vector<double> last_hs_, last_to_;  // per foot: the IMU events already taken
  std::vector<GaitEvent> events_;
  std::size_t frames_ = 0;
  double t_first_ = kMissing, t_last_ = kMissing;
};

/// One stride of a foot: heel strike to the next heel strike of the same foot.
struct Stride {
  std::size_t foot = 0;
  double t_begin = 0.0, t_end = 0.0;  ///< s
  double t_toe_off = kMissing;        ///< the toe-off in between (NaN if none)
  bool steady = false;                ///< see strides_of()
};

/// The strides of every foot, in time order of their start. A stride is *steady* when it starts
/// at or after `t_from`, is not among the first two strides of its foot after `t_from` (gait
/// initiation), has a toe-off, and its duration is within 15 % of the median stride time of its
/// foot (over strides after t_from): the gait-start transient and turns or stops are left out.
std::vector<Stride> strides_of(const std::vector<GaitEvent>& events, std::size_t feet,
                               double t_from = -1e300);

/// Temporal gait parameters over the steady strides (docs/evaluation.md).
struct GaitParameters {
  std::size_t strides = 0;                    ///< steady strides, all feet
  double stride_time_s = kMissing;            ///< mean, all feet
  double stride_time_sd_s = kMissing;         ///< SD
  double cadence_steps_min = kMissing;        ///< 60 * 2 / mean stride time (two steps a stride)
  std::vector<double> stance_pct;             ///< per foot: mean stance % of the stride
  double double_support_pct = kMissing;       ///< mean % of the stride with two feet loaded
  std::vector<std::size_t> strides_per_foot;  ///< steady strides per foot
};

/// Gait parameters of the steady strides of `strides` (events for the double support).
GaitParameters gait_parameters(const std::vector<GaitEvent>& events, std::size_t feet,
                               const std::vector<Stride>& strides);

/// A SensorDriver that forwards to another and shows every frame read to a callback (event
/// detection, reference collection in step with the engine: run_recording() steps every frame it
/// reads exactly once, in order).
class TapDriver final : public SensorDriver {
 public:
  TapDriver(SensorDriver& inner, std::function<void(const Frame&)> on_frame)
      : inner_(inner), on_frame_(std::move(on_frame)) {}
  void open(const std::string& location) override { inner_.open(location); }
  const RecordingLayout& layout() const override { return inner_.layout(); }
  bool read(Frame& frame) override {
    const bool more = inner_.read(frame);
    if (more) on_frame_(frame);
    return more;
  }
  std::string recording_description() const override { return inner_.recording_description(); }

 private:
  SensorDriver& inner_;
  std::function<void(const Frame&)> on_frame_;
};

}  // namespace kinfuse::core::events
