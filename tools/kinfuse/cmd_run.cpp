// kinfuse run: a recording through a kinematic chain, estimates written as CSV, .mot and .sto.
#include <unistd.h>

#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli_args.hpp"
#include "commands.hpp"
#include "kinfuse/file_recording_driver.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/eval/run_checks.hpp"
#include "kinfuse_core/output_guard.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

/// A one-line progress display on a terminal (stderr), redrawn at most 10 times a second and
/// only once the run has taken more than half a second (short recordings show nothing).
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), start_(Clock::now()) {}
  void update(double t, std::size_t frames) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 0.5 || std::chrono::duration<double>(now - last_).count() < 0.1) return;
    last_ = now;
    shown_ = true;
    std::fprintf(stderr, "\r  t = %9.2f s  %10zu samples  %6.1f s elapsed", t, frames, elapsed);
    std::fflush(stderr);
  }
  void clear() {
    if (shown_) std::fprintf(stderr, "\r%60s\r", "");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_, last_;
};

void print_help(std::ostream& os, const po::options_description& opts) {
  os << "usage: kinfuse run --config TOPOLOGY --recording FILE --out PREFIX [options]\n"
        "       kinfuse run --config TOPOLOGY --driver GENERATOR --out PREFIX [options]\n\n"
        "Runs a recording through the kinematic chain the topology describes and writes\n"
        "PREFIX_estimates.csv, PREFIX.mot (joint angles) and PREFIX.sto (orientations).\n"
        "One recording description is used: --description FILE if given (it replaces the\n"
        "file beside the recording), else the one the driver carries, else\n"
        "<trial>_description.yaml next to FILE. Without --recording the driver is opened with\n"
        "an empty location: a generator (simulated_walk, or a plugin of yours) streams its\n"
        "data, a file driver refuses. Outputs are written completely or not at all.\n"
        "The estimate is causal unless asked otherwise: --offline (or the topology's\n"
        "mode: offline) uses the whole recording, forward and backward; --lag SECONDS\n"
        "estimates every sample from the recording up to SECONDS later (docs/offline.md).\n\n"
     << opts << "\nOverrides (--set, repeatable, applied in order):\n"
     << core::override_help();
}
}  // namespace

int cmd_run(int argc, char** argv) {
  std::string config, recording, out, description, driver_name;
  std::vector<std::string> overrides, plugin_paths, driver_params, recordings;
  bool quiet = false;
  EstimationFlags estimation;
  po::options_description opts("options");
  opts.add_options()("help,h", "show this help")(
      "config,c", po::value(&config)->value_name("TOPOLOGY"), "topology file (configs/*.yaml)")(
      "recording,r", po::value(&recordings)->value_name("FILE")->composing(),
      "recording to run: a file, a folder of vendor exports, or one of several files "
      "(repeatable); omit for a generator driver, which reads no file")(
      "out,o", po::value(&out)->value_name("PREFIX"), "output prefix (directories are created)")(
      "description,d", po::value(&description)->value_name("FILE"),
      "recording description; replaces <trial>_description.yaml next to the recording (used "
      "when this is not given)")("set,s",
                                 po::value(&overrides)->value_name("KEY=VALUE")->composing(),
                                 "override a configuration value (see below)")(
      "driver", po::value(&driver_name)->value_name("NAME"),
      "SensorDriver plugin reading the recording (default: the description's or topology's "
      "driver:, else csv)")(
      "driver-param", po::value(&driver_params)->value_name("KEY=VALUE")->composing(),
      "a parameter of the driver (repeatable; kinfuse plugins show NAME lists them)")(
      "plugin-path", po::value(&plugin_paths)->value_name("DIR")->composing(), kPluginPathHelp)(
      "quiet,q", po::bool_switch(&quiet), "no progress bar and no summary line");
  estimation.add_to(opts, true);
  po::variables_map vm;
  const Command command("run", opts, print_help);
  if (const auto exit_code = command.parse(argc, argv, vm)) return *exit_code;
  if (config.empty() || out.empty()) return command.usage_error("--config and --out are required");
  for (std::string& o : estimation.overrides(vm)) overrides.push_back(std::move(o));
  for (const std::string& r : recordings) {
    recording += (recording.empty() ? "" : std::string(1, kLocationSeparator)) + r;
  }
  // No output on an input (by path, hard link or symlink), before anything is read.
  std::vector<core::NamedPath> inputs_of_run;
  for (const std::string& r : recordings.empty() ? std::vector<std::string>{""} : recordings) {
    for (core::NamedPath& p : core::recording_inputs(config, r, description))
      inputs_of_run.push_back(std::move(p));
  }
  core::check_outputs(inputs_of_run, core::run_outputs(out));

  // Loader, driver, description, overrides and chain: one assembly (run_assembly.hpp), checked
  // before any data is read.
  core::RunInputs inputs;
  inputs.topology = config;
  inputs.overrides = overrides;
  inputs.recording = recording;
  if (!description.empty()) inputs.description = fs::path(description);
  inputs.driver = driver_name;
  inputs.driver_params = driver_params;
  inputs.plugin_paths.assign(plugin_paths.begin(), plugin_paths.end());
  core::AssembledRun run = core::assemble_run(inputs);
  for (const std::string& note : run.notes) std::cerr << "kinfuse run: note: " << note << "\n";
  core::Chain& chain = *run.chain;
  SensorDriver* driver = run.driver.get();

  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  core::EstimateOutputs outputs(out);

  ProgressLine progress(!quiet && ::isatty(STDERR_FILENO) != 0);
  core::RunOptions options;
  options.progress = [&](double t, std::size_t frames) { progress.update(t, frames); };
  core::RunSummary summary;
  std::vector<std::string> smoother_notes;  // segments left causal by a smoothed run
  core::eval::RunChecks checks(chain, *driver, outputs, recording);  // events, plausibility
  checks.input().expect_description(run.description);  // a calibration of another recording
  try {
    summary = core::run_assembled(run, checks.driver(), checks.sink(), options, &smoother_notes);
  } catch (...) {
    progress.clear();
    throw;
  }
  progress.clear();
  for (const std::string& note : smoother_notes) std::cerr << "kinfuse run: note: " << note << "\n";
  checks.finish(out, std::cerr);
  if (const std::string w = core::eval::run_summary_warning(summary); !w.empty())  // never silent
    std::cerr << "kinfuse run: warning: " << w << "\n";
  if (!quiet) {
    const std::string source =
        recording.empty() ? "driver " + run.driver_name + " (no recording file)" : recording;
    const core::SmoothingOptions& smoothing = run.topology.smoothing;
    std::string mode;  // nothing for the causal default
    if (smoothing.mode == core::EstimationMode::kOffline) mode = " (offline)";
    if (smoothing.mode == core::EstimationMode::kFixedLag) {
      char lag[64];
      std::snprintf(lag, sizeof lag, " (fixed lag %g s)", smoothing.lag_s);
      mode = lag;
    }
    std::printf(
        "%s: %zu samples%s, %.2f s of recording, %zu root switches, %zu no-load samples, "
        "%.3f s, real-time factor %.0f; wrote %s_estimates.csv, %s.mot, %s.sto\n",
        source.c_str(), summary.samples, mode.c_str(), summary.duration_s, summary.root_switches,
        summary.no_load_samples, summary.wall_s, summary.realtime_factor, out.c_str(), out.c_str(),
        out.c_str());
  }
  return 0;
}

}  // namespace kinfuse::cli
