// Smoothed runs (offline.hpp): two-filter smoothing of a whole chain.
//
// Offline: the recording is read once into compact storage (SampleStore: the chain's inputs
// only). Pass 1 runs the forward chain and keeps every smoothed segment's E_q and smoothing
// covariance. Pass 2 runs a second chain from the factory on the time-reversed recording
// (smoothing.hpp: gyroscope negated, time mirrored), started from the forward filters' end
// states (Smoothable::reversed_start), so joint accelerations, constraints, the heading gauge and
// root switching all run backward too; at each frame the two estimates are fused segment by
// segment (fuse_two_filter) and the fused E_q kept. Pass 3 runs a third chain forward again
// (deterministic: it retraces pass 1 exactly) to regenerate every output field, replaces the
// smoothed segments' orientations by the fused ones, recomputes the joint angles from them and
// writes the outputs in time order. Memory: 8 (1 + 9 I + 4 J) bytes per frame for the samples
// and 56 bytes per frame and smoothed segment for the estimates (docs/design/offline-smoother.md).
#include "kinfuse_core/offline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "../chain/filter_guard.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse/kinematics.hpp"
#include "kinfuse/smoothing.hpp"
#include "kinfuse_core/start_up.hpp"
#include "sample_store.hpp"

namespace kinfuse::core {

namespace {

using Clock = std::chrono::steady_clock;
using offline::EstimateStore;
using offline::SampleStore;

/// The smoothing capability of every segment of `chain` (nullptr where there is none).
std::vector<Smoothable*> smoothables(Chain& chain) {
  std::vector<Smoothable*> out(chain.segment_count(), nullptr);
  for (std::size_t s = 0; s < chain.segment_count(); ++s) out[s] = smoothing(chain.filter(s));
  return out;
}

/// The smoothing capability of every segment of `chain`; `notes` gets one line per segment
/// without it; *any says whether one segment has it.
std::vector<Smoothable*> smoothables_noted(Chain& chain, std::vector<std::string>* notes,
                                           bool* any) {
  std::vector<Smoothable*> caps = smoothables(chain);
  *any = false;
  for (std::size_t s = 0; s < caps.size(); ++s) {
    if (caps[s]) {
      *any = true;
    } else if (notes) {
      notes->push_back("segment '" + chain.segment_name(s) +
                       "': its filter has no smoothing (no Smoothable capability): estimated "
                       "causal");
    }
  }
  return caps;
}

/// The start of a time-reversed pass for every segment of `chain` from its current state: the
/// filter's own where it is Smoothable, else one built from its estimate (q0, gravity, field).
std::vector<StillPeriod> reversed_starts(Chain& chain, const std::vector<Smoothable*>& caps) {
  std::vector<StillPeriod> out(chain.segment_count());
  for (std::size_t s = 0; s < chain.segment_count(); ++s) {
    if (caps[s]) {
      out[s] = caps[s]->reversed_start();
      continue;
    }
    Filter& f = chain.filter(s);
    const Quat q = f.estimate().q.normalized();
    StillPeriod p;
    p.q0 = q;
    p.acc = rotate_inverse(q, -gravity_earth());
    const Vec3 field = f.earth_field();
    if (all_finite(field)) p.mag = rotate_inverse(q, field);
    p.gyr.setZero();  // bias unknown to the host: the filter's own start-up
    out[s] = p;
  }
  return out;
}

/// The frames of the initial still period, as run_recording() takes them: from the first
/// frame while t - t_first < still_seconds (at least one frame). Checks that time increases.
std::size_t still_frames(const SampleStore& samples, double still_seconds) {
  const double t_first = samples.t(0);
  std::size_t n = 1;
  while (n < samples.size()) {
    if (!(samples.t(n) > samples.t(n - 1))) {
      throw DataError(
          "time does not increase in the still period: t = " + std::to_string(samples.t(n)) +
          " s after " + std::to_string(samples.t(n - 1)) + " s");
    }
    if (samples.t(n) - t_first >= still_seconds) break;
    ++n;
  }
  return n;
}

RunSummary run_offline(Chain& forward, const ChainFactory& make_chain, SensorDriver& driver,
                       OutputSink& sink, const RunOptions& options,
                       std::vector<std::string>* notes) {
  const auto wall_start = Clock::now();
  RunSummary summary;
  const RecordingLayout& layout = driver.layout();
  Frame frame;
  frame.resize_for(layout);
  SampleStore samples(layout.imu_sources.size(), layout.insole_sources.size());
  while (driver.read(frame)) samples.add(frame);
  if (samples.size() == 0) throw DataError("the recording has no samples");
  const std::size_t N = samples.size();
  const double t_first = samples.t(0), t_last = samples.t(N - 1);

  // Start-up exactly as run_recording().
  const std::size_t n_still = still_frames(samples, forward.topology().startup.still_seconds);
  summary.still_frames = n_still;
  StillAccumulator still = forward.make_still_accumulator();
  for (std::size_t k = 0; k < n_still; ++k) {
    samples.load(k, frame);
    still.add(frame);
  }
  double dt0 = still.mean_dt();
  if (!(dt0 > 0.0)) dt0 = n_still < N ? samples.t(n_still) - t_first : 0.01;
  if (!(dt0 > 0.0)) dt0 = 0.01;
  const std::vector<StillPeriod> start = still.result();

  bool any = false;
  const std::vector<Smoothable*> caps = smoothables_noted(forward, notes, &any);
  const std::size_t S = forward.segment_count();

  double step_s = 0.0;
  auto timed_step = [&](Chain& chain, const Frame& f) -> const ChainOutput& {
    const auto a = Clock::now();
    const ChainOutput& out = chain.step(f);
    step_s += std::chrono::duration<double>(Clock::now() - a).count();
    return out;
  };

  // Pass 1: forward, keeping the smoothed segments' estimates.
  forward.initialise(start, t_first - dt0);
  EstimateStore fused(S, any ? N : 0);
  for (std::size_t k = 0; k < N; ++k) {
    samples.load(k, frame);
    const ChainOutput& out = timed_step(forward, frame);
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s]) fused.set(k, s, {out.segments[s].q, caps[s]->smoothing_covariance()});
  }

  if (any) {
    // Pass 2: backward from the forward end states, fused frame by frame.
    std::unique_ptr<Chain> backward = make_chain();
    if (!backward || backward->segment_count() != S)
      throw UsageError("run_recording_smoothed: the chain factory built a different chain");
    const std::vector<Smoothable*> bcaps = smoothables(*backward);
    // The backward chain starts at the last frame, in the forward's end state; the last frame's
    // fused estimate is the forward one.
    const double t_mirror = t_first + t_last;
    backward->initialise(reversed_starts(forward, caps), t_mirror - t_last);
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s] && bcaps[s]) bcaps[s]->continue_reversed(forward.filter(s));
    for (std::size_t i = N - 1; i-- > 0;) {
      samples.load_reversed(i, frame, t_mirror);
      const ChainOutput& out = timed_step(*backward, frame);
      for (std::size_t s = 0; s < S; ++s) {
        if (!caps[s] || !bcaps[s]) continue;
        const OrientationEstimate b{out.segments[s].q, bcaps[s]->smoothing_covariance()};
        fused.set(i, s, fuse_two_filter(fused.get(i, s), b));
      }
    }
  }

  // Pass 3: forward again for every output field, with the fused orientations.
  std::unique_ptr<Chain> again;
  Chain* out_chain = &forward;
  if (any) {
    again = make_chain();
    if (!again || again->segment_count() != S)
      throw UsageError("run_recording_smoothed: the chain factory built a different chain");
    again->initialise(start, t_first - dt0);
    out_chain = again.get();
  } else {
    forward.initialise(start, t_first - dt0);
  }
  sink.begin(forward);
  HealthTally health(S);
  ChainOutput out = out_chain->output();
  for (std::size_t k = 0; k < N; ++k) {
    samples.load(k, frame);
    const ChainOutput& o = timed_step(*out_chain, frame);
    out = o;
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s]) out.segments[s].q = fused.q(k, s).normalized();
    out_chain->update_joint_angles(out);
    if (out.switched) ++summary.root_switches;
    if (out.no_load) ++summary.no_load_samples;
    health.add(out);
    ++summary.samples;
    sink.write(out);
    if (options.progress && options.progress_every > 0 &&
        summary.samples % options.progress_every == 0)
      options.progress(frame.t, summary.samples);
  }
  sink.finish();
  health.fill(summary);
  summary.duration_s = t_last - t_first;
  summary.step_wall_s = step_s;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.duration_s / summary.wall_s : 0.0;
  return summary;
}

/// Fixed-lag smoothing over a sliding window: the forward chain steps every frame as it is read;
/// every B = max(1, Ls / 2) frames (Ls = the lag in frames) a backward chain restarts from the
/// forward end state at the newest frame n and runs back to n - Ls, and the B oldest of those
/// frames are fused; each frame k is written when frame k + Ls has been read (L late), smoothed
/// with between Ls - B + 1 and Ls frames of its future. Rings sized at start-up hold the last
/// Ls + 1 frames' samples, forward outputs and estimates: nothing is allocated per step.
RunSummary run_fixed_lag(Chain& forward, const ChainFactory& make_chain, SensorDriver& driver,
                         OutputSink& sink, const RunOptions& options, double lag_s,
                         std::vector<std::string>* notes) {
  const auto wall_start = Clock::now();
  RunSummary summary;
  const RecordingLayout& layout = driver.layout();

  StartUp start = start_up(forward, driver);
  summary.still_frames = start.still_frames.size();
  const double t_first = start.t_first, dt0 = start.dt0;
  Frame& frame = start.next;
  bool more = start.more;
  std::vector<Frame>& still_frames = start.still_frames;

  bool any = false;
  const std::vector<Smoothable*> caps = smoothables_noted(forward, notes, &any);
  const std::size_t S = forward.segment_count();
  const std::size_t Ls =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(lag_s / dt0)));
  const std::size_t B = std::max<std::size_t>(1, Ls / 2);
  const std::size_t R = Ls + 1;
  SampleStore samples(layout.imu_sources.size(), layout.insole_sources.size(), R);
  EstimateStore est(S, R, true), fused(S, R, true);
  std::vector<ChainOutput> outs(R, forward.output());
  std::unique_ptr<Chain> backward;
  std::vector<Smoothable*> bcaps;
  std::vector<StillPeriod> starts(S);
  if (any) {
    backward = make_chain();
    if (!backward || backward->segment_count() != S)
      throw UsageError("run_recording_smoothed: the chain factory built a different chain");
    bcaps = smoothables(*backward);
  }
  Frame bframe;
  bframe.resize_for(layout);
  double t_back = 0.0;  // the backward chain's own time, increasing over all its restarts

  sink.begin(forward);
  HealthTally health(S);
  double step_s = 0.0;
  ChainOutput out = forward.output();
  std::size_t written = 0;
  // The backward pass from the newest frame n over [lo, n], fusing frames [lo, hi].
  auto smooth_window = [&](std::size_t n, std::size_t lo, std::size_t hi) {
    if (!any) return;
    const auto a = Clock::now();
    for (std::size_t s = 0; s < S; ++s) {
      Filter& f = forward.filter(s);
      if (caps[s]) {
        starts[s] = caps[s]->reversed_start();
      } else {
        const Quat q = f.estimate().q.normalized();
        starts[s] = StillPeriod{};
        starts[s].q0 = q;
        starts[s].acc = rotate_inverse(q, -gravity_earth());
        if (all_finite(f.earth_field())) starts[s].mag = rotate_inverse(q, f.earth_field());
        starts[s].gyr.setZero();
      }
    }
    t_back += 1.0;  // a gap the switching policy sees as a new start
    const double t_mirror = t_back + samples.t(n);
    backward->initialise(starts, t_back);
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s] && bcaps[s]) bcaps[s]->continue_reversed(forward.filter(s));
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s] && n <= hi) fused.set(n, s, est.get(n, s));
    for (std::size_t i = n; i-- > lo;) {
      samples.load_reversed(i, bframe, t_mirror);
      const ChainOutput& bo = backward->step(bframe);
      if (i > hi) continue;
      for (std::size_t s = 0; s < S; ++s) {
        if (!caps[s] || !bcaps[s]) continue;
        fused.set(
            i, s,
            fuse_two_filter(est.get(i, s), {bo.segments[s].q, bcaps[s]->smoothing_covariance()}));
      }
    }
    t_back = t_mirror - samples.t(lo);
    step_s += std::chrono::duration<double>(Clock::now() - a).count();
  };
  auto emit = [&](std::size_t k) {
    out = outs[k % R];
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s]) out.segments[s].q = fused.q(k, s).normalized();
    forward.update_joint_angles(out);
    sink.write(out);
    ++written;
  };
  auto consume = [&](const Frame& f) {
    const std::size_t n = samples.size();
    samples.add(f);
    const auto a = Clock::now();
    const ChainOutput& o = forward.step(f);
    step_s += std::chrono::duration<double>(Clock::now() - a).count();
    if (o.switched) ++summary.root_switches;
    if (o.no_load) ++summary.no_load_samples;
    health.add(o);
    ++summary.samples;
    outs[n % R] = o;
    for (std::size_t s = 0; s < S; ++s)
      if (caps[s]) est.set(n, s, {o.segments[s].q, caps[s]->smoothing_covariance()});
    if (n >= Ls) {
      const std::size_t k = n - Ls;  // the frame written now
      if ((k % B) == 0) smooth_window(n, k, std::min(n, k + B - 1));
      emit(k);
    }
    if (options.progress && options.progress_every > 0 &&
        summary.samples % options.progress_every == 0)
      options.progress(f.t, summary.samples);
  };
  for (const Frame& f : still_frames) consume(f);
  still_frames.clear();
  still_frames.shrink_to_fit();
  while (more) {
    consume(frame);
    more = driver.read(frame);
  }
  // The end of the recording: the frames not yet written, from one last backward pass.
  const std::size_t N = samples.size();
  if (written < N) {
    smooth_window(N - 1, written, N - 1);
    while (written < N) emit(written);
  }
  sink.finish();
  health.fill(summary);
  summary.duration_s = samples.t(N - 1) - t_first;
  summary.step_wall_s = step_s;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.duration_s / summary.wall_s : 0.0;
  return summary;
}

}  // namespace

RunSummary run_recording_smoothed(Chain& forward, const ChainFactory& make_chain,
                                  SensorDriver& driver, OutputSink& sink, const RunOptions& options,
                                  const SmoothingOptions& smoothing,
                                  std::vector<std::string>* notes) {
  switch (smoothing.mode) {
    case EstimationMode::kCausal:
      return run_recording(forward, driver, sink, options);
    case EstimationMode::kOffline:
      return run_offline(forward, make_chain, driver, sink, options, notes);
    case EstimationMode::kFixedLag:
      break;
  }
  if (!(smoothing.lag_s > 0.0) || !std::isfinite(smoothing.lag_s))
    throw UsageError("run_recording_smoothed: lag_s must be positive and finite (got " +
                     std::to_string(smoothing.lag_s) + ")");
  return run_fixed_lag(forward, make_chain, driver, sink, options, smoothing.lag_s, notes);
}

}  // namespace kinfuse::core
