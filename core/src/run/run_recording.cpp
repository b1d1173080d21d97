// run_recording(): a driver read to its end through a chain (chain.hpp).
#include <chrono>

#include "../chain/filter_guard.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/start_up.hpp"

namespace kinfuse::core {

StartUp start_up(Chain& chain, SensorDriver& driver) {
  const double still_seconds = chain.topology().startup.still_seconds;
  // Allocation is fine here, before the run.
  StartUp start;
  Frame& frame = start.next;
  frame.resize_for(driver.layout());
  StillAccumulator still = chain.make_still_accumulator();
  bool more = driver.read(frame);
  if (!more) throw DataError("the recording has no samples");
  start.t_first = frame.t;
  std::vector<Frame>& still_frames = start.still_frames;
  while (more) {
    if (!still_frames.empty() && !(frame.t > still_frames.back().t)) {
      throw DataError("time does not increase in the still period: t = " + std::to_string(frame.t) +
                      " s after " + std::to_string(still_frames.back().t) + " s");
    }
    if (!still_frames.empty() && frame.t - start.t_first >= still_seconds) break;
    still.add(frame);
    still_frames.push_back(frame);
    more = driver.read(frame);
  }
  start.more = more;
  double dt0 = still.mean_dt();
  if (!(dt0 > 0.0)) dt0 = more ? frame.t - start.t_first : 0.01;
  if (!(dt0 > 0.0)) dt0 = 0.01;
  start.dt0 = dt0;
  chain.initialise(still.result(), start.t_first - dt0);
  return start;
}

RunSummary run_recording(Chain& chain, SensorDriver& driver, OutputSink& sink,
                         const RunOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto wall_start = Clock::now();
  RunSummary summary;

  StartUp start = start_up(chain, driver);
  summary.still_frames = start.still_frames.size();
  const double t_first = start.t_first;
  Frame& frame = start.next;
  bool more = start.more;
  std::vector<Frame>& still_frames = start.still_frames;

  sink.begin(chain);
  HealthTally health(chain.segment_count());  // out-of-range and restarted filters
  double step_s = 0.0;
  double t_last = t_first;
  auto consume = [&](const Frame& f) {
    const auto a = Clock::now();
    const ChainOutput& out = chain.step(f);
    step_s += std::chrono::duration<double>(Clock::now() - a).count();
    if (out.switched) ++summary.root_switches;
    if (out.no_load) ++summary.no_load_samples;
    health.add(out);
    ++summary.samples;
    t_last = f.t;
    sink.write(out);
    if (options.progress && options.progress_every > 0 &&
        summary.samples % options.progress_every == 0) {
      options.progress(f.t, summary.samples);
    }
  };
  for (const Frame& f : still_frames) consume(f);
  still_frames.clear();
  still_frames.shrink_to_fit();
  while (more) {
    consume(frame);
    more = driver.read(frame);
  }
  sink.finish();
  health.fill(summary);
  summary.duration_s = t_last - t_first;
  summary.step_wall_s = step_s;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.duration_s / summary.wall_s : 0.0;
  return summary;
}

}  // namespace kinfuse::core
