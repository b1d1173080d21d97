// The Python module's contact with the engine (session.hpp). This mirrors what
// tools/kinfuse/cmd_run.cpp, cmd_simulate.cpp and cmd_compare.cpp do today.
#include "session.hpp"

#include <dlfcn.h>

#include <cstring>
#include <fstream>
#include <numbers>
#include <optional>
#include <type_traits>

#include "kinfuse_core/atomic_file.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/eval/paper.hpp"
#include "kinfuse_core/eval/report.hpp"
#include "kinfuse_core/eval/run_checks.hpp"
#include "kinfuse_core/recording_writer.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_core/topology.hpp"

#ifndef KINFUSE_PY_LIB_TO_BIN
#error "KINFUSE_PY_LIB_TO_BIN (the path from the library folder to the bin folder) is not defined"
#endif

namespace kinfuse::python {
namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// Quaternion with w >= 0, as the estimate CSV writes it.
Quat canonical(const Quat& q) {
  return q.w() < 0.0 ? Quat(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

/// Collects the outputs of a run into an EstimatesTable, column by column.
class TableSink final : public core::OutputSink {
 public:
  explicit TableSink(std::size_t expected_rows) : expected_(expected_rows) {}
  void begin(const core::Chain& chain) override {
    table.columns = core::EstimateCsvWriter::columns(chain);
    segments_ = chain.segment_count();
    joints_ = chain.joint_count();
    table.root_column = 1 + 4 * segments_ + 3 * joints_;
    table.no_load_column = table.root_column + 1;
    table.values.assign(table.columns.size(), {});
    for (std::size_t c = 0; c < table.columns.size(); ++c)
      if (c != table.root_column && c != table.no_load_column) table.values[c].reserve(expected_);
    table.root.reserve(expected_);
    table.no_load.reserve(expected_);
    for (std::size_t s = 0; s < segments_; ++s) table.segments.push_back(chain.segment_name(s));
    for (std::size_t s = 0; s < segments_; ++s)  // `magnetometer: auto`
      if (chain.topology().segments[s].magnetometer == "auto") mag_auto_.push_back(s);
  }
  void write(const core::ChainOutput& out) override {
    auto& v = table.values;
    std::size_t c = 0;
    v[c++].push_back(out.t);
    for (const SegmentEstimate& e : out.segments) {
      const Quat q = canonical(e.q);
      v[c++].push_back(q.w());
      v[c++].push_back(q.x());
      v[c++].push_back(q.y());
      v[c++].push_back(q.z());
    }
    for (const Vec3& a : out.joint_angles)
      for (int k = 0; k < 3; ++k) v[c++].push_back(a[k] * kRadToDeg);
    c += 2;  // root, no_load
    table.root.push_back(static_cast<std::int32_t>(out.root));
    table.no_load.push_back(out.no_load ? 1 : 0);
    for (const SegmentEstimate& e : out.segments) {
      v[c++].push_back(e.diagnostics.innovation_norm);
      v[c++].push_back(e.diagnostics.covariance_trace);
    }
    for (const core::JointConstraintDiagnostics& k : out.constraints) {  // hinges
      if (!k.active) continue;
      v[c++].push_back(k.residual * kRadToDeg);
      v[c++].push_back(k.excitation);
      v[c++].push_back(k.flagged ? 1.0 : 0.0);
    }
    for (std::size_t s : mag_auto_) v[c++].push_back(out.mag_used[s] ? 1.0 : 0.0);
  }
  EstimatesTable table;

 private:
  std::size_t expected_;
  std::size_t segments_ = 0, joints_ = 0;
  std::vector<std::size_t> mag_auto_;  ///< segments with `magnetometer: auto`
};

/// DataErrors of the configuration phase become ConfigErrors (same message).
template <class F>
auto config_phase(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ConfigError&) {
    throw;
  } catch (const DataError& e) {
    throw ConfigError(e.what());
  }
}

/// The run's inputs as run_assembly.hpp takes them (the one assembly the command uses too).
core::RunInputs run_inputs(const RunRequest& r) {
  core::RunInputs in;
  in.topology = r.config;
  in.overrides = r.overrides;
  if (r.description.kind == Description::Kind::kFile)
    in.description = fs::path(r.description.value);
  if (r.description.kind == Description::Kind::kText) in.description_text = r.description.value;
  in.plugin_paths = r.plugin_paths;
  const fs::path bundled = bundled_plugin_dir();
  if (!bundled.empty()) in.plugin_paths.push_back(bundled);
  return in;
}

/// Assembles (errors before the first sample become ConfigErrors) and runs into a table.
EstimatesTable run_assembled(const RunRequest& r, core::RunInputs inputs,
                             std::size_t expected_rows) {
  core::AssembledRun run = config_phase([&] { return core::assemble_run(inputs); });
  TableSink sink(expected_rows);
  core::RunOptions options;
  if (r.poll) options.progress = [&](double, std::size_t) { r.poll(); };
  options.progress_every = 4096;
  // The checks of `kinfuse run` (run_checks.hpp): gait events, input and plausibility checks.
  const std::string name = inputs.recording_name.empty() ? inputs.recording : inputs.recording_name;
  core::eval::RunChecks checks(*run.chain, *run.driver, sink, name);
  checks.input().expect_description(run.description);
  std::vector<std::string> smoother_notes;  // segments a smoothed run left causal
  const core::RunSummary summary =
      core::run_assembled(run, checks.driver(), checks.sink(), options, &smoother_notes);
  sink.table.summary = summary;
  sink.table.warnings = checks.warnings();
  if (std::string w = core::eval::run_summary_warning(summary); !w.empty())
    sink.table.warnings.push_back(std::move(w));
  sink.table.notes = run.notes;
  sink.table.notes.insert(sink.table.notes.end(), smoother_notes.begin(), smoother_notes.end());
  sink.table.feet = checks.detector().feet();
  sink.table.events = checks.detector().events();
  return std::move(sink.table);
}

/// The recording columns of a layout, named as RecordingWriter names them.
std::vector<std::string> recording_columns(const RecordingLayout& layout) {
  std::vector<std::string> c{"t_s"};
  static const char* kAxes[3] = {"x", "y", "z"};
  for (const std::string& s : layout.imu_sources) {
    for (const char* a : kAxes) c.push_back(s + "_gyr_" + a + "_rad_s");
    for (const char* a : kAxes) c.push_back(s + "_acc_" + a + "_m_s2");
    for (const char* a : kAxes) c.push_back(s + "_mag_" + a + "_uT");
  }
  for (const std::string& s : layout.insole_sources) {
    c.push_back(s + "_force_n");
    for (const char* a : kAxes) c.push_back(s + "_cop_" + a + "_m");
  }
  for (const std::string& s : layout.reference_quats)
    for (const char* a : {"w", "x", "y", "z"}) c.push_back(s + "_ref_q" + a);
  for (const std::string& s : layout.reference_scalars) c.push_back(s);
  return c;
}

}  // namespace

fs::path bundled_plugin_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&core::load_config_file), &info) == 0 ||
      info.dli_fname == nullptr)
    return {};
  return (fs::path(info.dli_fname).parent_path() / "kinfuse" / "plugins").lexically_normal();
}

fs::path bundled_executable() {
  return (bundled_plugin_dir() / ".." / ".." / KINFUSE_PY_LIB_TO_BIN / "kinfuse")
      .lexically_normal();
}

std::vector<fs::path> plugin_search_paths(const std::vector<fs::path>& extra) {
  std::vector<fs::path> paths = core::PluginLoader::default_search_paths(extra);
  const fs::path bundled = bundled_plugin_dir();
  if (!bundled.empty()) paths.push_back(bundled);
  return paths;
}

EstimatesTable run_file(const RunRequest& r, const fs::path& recording) {
  core::RunInputs inputs = run_inputs(r);
  inputs.recording = recording.string();
  inputs.driver = r.driver;
  // A first guess at the row count (about 500 bytes a row), to avoid most regrowth.
  std::error_code ec;
  const auto bytes = fs::file_size(recording, ec);
  const std::size_t guess = ec ? 0 : static_cast<std::size_t>(bytes / 500);
  return run_assembled(r, std::move(inputs), guess);
}

EstimatesTable run_source(const RunRequest& r, std::shared_ptr<SensorDriver> source,
                          const std::string& name, std::size_t expected_rows) {
  source->open(name);
  core::RunInputs inputs = run_inputs(r);
  inputs.recording_name = name;
  inputs.source = std::move(source);
  return run_assembled(r, std::move(inputs), expected_rows);
}

std::vector<core::PluginDescription> list_plugins(const std::vector<fs::path>& extra) {
  core::PluginLoader loader(plugin_search_paths(extra));
  return loader.plugins();
}

std::vector<ParamSpec> plugin_parameters(const std::string& name,
                                         const std::vector<fs::path>& extra) {
  core::PluginLoader loader(plugin_search_paths(extra));
  return loader.parameters(name);
}

SimulatedRecording simulate(const RawParams& params, const std::vector<fs::path>& extra) {
  core::PluginLoader loader(plugin_search_paths(extra));
  std::shared_ptr<SensorDriver> driver =
      loader.create<SensorDriver>("simulated_walk", params, "sensor driver simulated_walk");
  driver->open("");
  const RecordingLayout& layout = driver->layout();
  SimulatedRecording rec;
  rec.columns = recording_columns(layout);
  rec.values.assign(rec.columns.size(), {});
  std::vector<double> scalar_factor;
  for (const std::string& s : layout.reference_scalars)
    scalar_factor.push_back(s.ends_with("_deg") ? 180.0 / std::numbers::pi : 1.0);
  Frame frame;
  frame.resize_for(layout);
  while (driver->read(frame)) {
    std::size_t c = 0;
    auto& v = rec.values;
    v[c++].push_back(frame.t);
    for (const ImuSample& s : frame.imus) {
      for (int i = 0; i < 3; ++i) v[c++].push_back(s.gyr(i));
      for (int i = 0; i < 3; ++i) v[c++].push_back(s.acc(i));
      for (int i = 0; i < 3; ++i) v[c++].push_back(s.mag(i));
    }
    for (const InsoleSample& s : frame.insoles) {
      v[c++].push_back(s.force);
      for (int i = 0; i < 3; ++i) v[c++].push_back(s.cop(i));
    }
    for (const ReferenceOrientation& q : frame.reference_quats) {
      v[c++].push_back(q.valid ? q.q.w() : kMissing);
      v[c++].push_back(q.valid ? q.q.x() : kMissing);
      v[c++].push_back(q.valid ? q.q.y() : kMissing);
      v[c++].push_back(q.valid ? q.q.z() : kMissing);
    }
    for (std::size_t i = 0; i < frame.reference_scalars.size(); ++i)
      v[c++].push_back(frame.reference_scalars[i] * scalar_factor[i]);
  }
  rec.description = driver->recording_description();
  return rec;
}

std::pair<fs::path, fs::path> simulate_files(const RawParams& params, const fs::path& out_dir,
                                             const std::string& trial,
                                             const std::vector<fs::path>& extra) {
  core::PluginLoader loader(plugin_search_paths(extra));
  std::shared_ptr<SensorDriver> driver =
      loader.create<SensorDriver>("simulated_walk", params, "sensor driver simulated_walk");
  driver->open("");
  const core::RecordingFiles files = core::write_recording_files(*driver, out_dir, trial);
  return {files.csv, files.description};
}

namespace {

/// The options every Python compare job shares: the caller's plugin directories, then the
/// package's bundled ones (as run_inputs() adds them to a run).
core::eval::CompareOptions compare_options(const Scoring& scoring,
                                           const std::vector<fs::path>& extra) {
  core::eval::CompareOptions options;
  options.alignment_skip_s = scoring.alignment_skip_s;
  options.score_skip_s = scoring.score_skip_s;
  options.window_s = scoring.window_s;
  options.plugin_paths = extra;
  const fs::path bundled = bundled_plugin_dir();
  if (!bundled.empty()) options.plugin_paths.push_back(bundled);
  return options;
}

}  // namespace

core::eval::TrialResult compare_job(const core::eval::VariantSpec& variant,
                                    const core::eval::RecordingSpec& recording,
                                    const Scoring& scoring, const std::vector<fs::path>& extra) {
  return core::eval::run_trial(variant, recording, compare_options(scoring, extra));
}

std::vector<core::eval::TrialResult> compare_threads(
    const std::vector<core::eval::VariantSpec>& variants,
    const std::vector<core::eval::RecordingSpec>& recordings, unsigned jobs, const Scoring& scoring,
    const std::vector<fs::path>& extra,
    std::function<void(const core::eval::TrialResult&)> on_done) {
  core::eval::CompareOptions options = compare_options(scoring, extra);
  options.jobs = jobs;
  options.on_done = std::move(on_done);
  return core::eval::run_compare(variants, recordings, options);
}

std::string write_compare_outputs(const std::vector<core::eval::TrialResult>& results,
                                  const CompareOutputOptions& o) {
  fs::create_directories(o.out_dir);
  core::eval::write_metrics_csv(o.out_dir / "metrics.csv", results);
  core::eval::write_cost_csv(o.out_dir / "cost.csv", results);
  core::eval::write_events_csvs(o.out_dir, results);
  std::string text = core::eval::format_summary_table(results);
  if (!o.markdown.empty()) {
    const std::string md = core::eval::format_summary_markdown(results) +
                           core::eval::format_paper_comparison_markdown(results);
    if (o.markdown == "-") {
      text += md;
    } else {
      core::write_text_file_atomic(o.markdown, md);
    }
  }
  if (o.report) {
    core::eval::ReportOptions ro;
    ro.title = o.title;
    ro.command_line = o.command_line;
    core::eval::write_html_report(o.out_dir / "report.html", results, ro);
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// TrialResult <-> bytes. A flat little-endian-as-the-host encoding: both ends are this module,
// same build, so no versioning beyond a leading tag.

namespace {

constexpr std::uint32_t kTrialTag = 0x6b665432;  // "kfT2"

class Writer {
 public:
  template <class T>
  requires std::is_arithmetic_v<T>
  void put(T v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    out.append(s);
  }
  void put(const Quat& q) {
    for (double v : {q.w(), q.x(), q.y(), q.z()}) put(v);
  }
  void put(const core::RunSummary& s) {
    put<std::uint64_t>(s.samples);
    put(s.duration_s);
    put<std::uint64_t>(s.root_switches);
    put<std::uint64_t>(s.no_load_samples);
    put<std::uint64_t>(s.still_frames);
    put(s.wall_s);
    put(s.step_wall_s);
    put(s.realtime_factor);
  }
  void put(const core::eval::MetricRow& m) {
    put(m.recording), put(m.variant), put(m.target), put(m.axis), put(m.window);
    const auto& s = m.score;
    put(s.window);
    put<std::uint64_t>(s.abs_error.n);
    put(s.abs_error.median), put(s.abs_error.q1), put(s.abs_error.q3);
    put(s.abs_error.whisker_lo), put(s.abs_error.whisker_hi);
    put(s.rmse), put(s.r), put(s.drift_per_minute);
  }
  void put(const core::eval::StrideExcerpt& e) {
    put(e.slot), put(e.t), put(e.right_root), put(e.est_deg), put(e.ref_deg);
  }
  void put(const core::eval::OrientationTrace& o) {
    put(o.segment), put(o.t), put(o.err_deg), put(o.q_we);
    put<std::uint64_t>(o.alignment_samples);
  }
  template <class T>
  void put(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    for (const auto& x : v) put(x);
  }
  std::string out;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : p_(s.data()), end_(s.data() + s.size()) {}
  template <class T>
  requires std::is_arithmetic_v<T>
  void get(T& v) {
    need(sizeof v);
    std::memcpy(&v, p_, sizeof v);
    p_ += sizeof v;
  }
  void get(std::string& s) {
    std::uint64_t n = 0;
    get(n);
    need(n);
    s.assign(p_, n);
    p_ += n;
  }
  void get(Quat& q) {
    double w, x, y, z;
    get(w), get(x), get(y), get(z);
    q = Quat(w, x, y, z);
  }
  void get(core::RunSummary& s) {
    std::uint64_t samples, switches, no_load, still;
    get(samples), get(s.duration_s), get(switches), get(no_load), get(still);
    get(s.wall_s), get(s.step_wall_s), get(s.realtime_factor);
    s.samples = samples, s.root_switches = switches, s.no_load_samples = no_load;
    s.still_frames = still;
  }
  void get(core::eval::MetricRow& m) {
    get(m.recording), get(m.variant), get(m.target), get(m.axis), get(m.window);
    auto& s = m.score;
    get(s.window);
    std::uint64_t n = 0;
    get(n);
    s.abs_error.n = n;
    get(s.abs_error.median), get(s.abs_error.q1), get(s.abs_error.q3);
    get(s.abs_error.whisker_lo), get(s.abs_error.whisker_hi);
    get(s.rmse), get(s.r), get(s.drift_per_minute);
  }
  void get(core::eval::StrideExcerpt& e) {
    get(e.slot), get(e.t), get(e.right_root), get(e.est_deg), get(e.ref_deg);
  }
  void get(core::eval::OrientationTrace& o) {
    get(o.segment), get(o.t), get(o.err_deg), get(o.q_we);
    std::uint64_t n = 0;
    get(n);
    o.alignment_samples = n;
  }
  template <class T>
  void get(std::vector<T>& v) {
    std::uint64_t n = 0;
    get(n);
    if (n > static_cast<std::uint64_t>(end_ - p_)) fail();  // every element takes >= 1 byte
    v.resize(n);
    for (auto& x : v) get(x);
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::uint64_t n) const {
    if (n > static_cast<std::uint64_t>(end_ - p_)) fail();
  }
  [[noreturn]] static void fail() {
    throw DataError("a compare result does not decode (truncated)");
  }
  const char* p_;
  const char* end_;
};

}  // namespace

std::string serialise(const core::eval::TrialResult& r) {
  Writer w;
  w.put(kTrialTag);
  w.put(r.recording), w.put(r.variant), w.put(r.error), w.put(r.summary);
  w.put(r.step_us_per_sample);
  w.put(r.joints), w.put(r.segments_scored), w.put(r.metrics), w.put(r.strides);
  w.put(r.orientation);
  w.put(r.warnings);
  return std::move(w.out);
}

core::eval::TrialResult deserialise(const std::string& bytes) {
  Reader rd(bytes);
  std::uint32_t tag = 0;
  rd.get(tag);
  if (tag != kTrialTag) throw DataError("not a kinfuse compare result");
  core::eval::TrialResult r;
  rd.get(r.recording), rd.get(r.variant), rd.get(r.error), rd.get(r.summary);
  rd.get(r.step_us_per_sample);
  rd.get(r.joints), rd.get(r.segments_scored), rd.get(r.metrics), rd.get(r.strides);
  rd.get(r.orientation);
  rd.get(r.warnings);
  if (!rd.done()) throw DataError("a compare result has trailing bytes");
  return r;
}

}  // namespace kinfuse::python
