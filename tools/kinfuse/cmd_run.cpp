// kinfuse run: a recording through a kinematic chain, estimates written as CSV, .mot and .sto.
#include <unistd.h>

#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/loader.hpp"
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
  os << "usage: kinfuse run --config TOPOLOGY --recording FILE --out PREFIX [options]\n\n"
        "Runs a recording through the kinematic chain the topology describes and writes\n"
        "PREFIX_estimates.csv, PREFIX.mot (joint angles) and PREFIX.sto (orientations).\n"
        "The recording description <trial>_description.yaml next to FILE is used if it exists\n"
        "(or --description FILE). Outputs are written completely or not at all.\n\n"
     << opts
     << "\nOverrides (--set, repeatable, applied in order):\n"
        "  <segment>.filter_params.KEY=VALUE   a filter parameter of one segment ('*' = all)\n"
        "  <segment>.model_params.KEY=VALUE    a segment-model parameter (q_si, points.J, ...)\n"
        "  <segment>.{imu,insole,root,model,filter}=VALUE\n"
        "  switching.policy=NAME, switching.params.KEY=VALUE\n"
        "  startup.still_seconds=S, startup.heading=per_segment|common\n"
        "  joints.<joint>.angles=PRESET\n";
}

}  // namespace

int cmd_run(int argc, char** argv) {
  std::string config, recording, out, description, driver_name = "csv";
  std::vector<std::string> overrides, plugin_paths;
  bool quiet = false;
  po::options_description opts("options");
  opts.add_options()("help,h", "show this help")(
      "config,c", po::value(&config)->value_name("TOPOLOGY"), "topology file (configs/*.yaml)")(
      "recording,r", po::value(&recording)->value_name("FILE"), "recording to run")(
      "out,o", po::value(&out)->value_name("PREFIX"), "output prefix (directories are created)")(
      "description,d", po::value(&description)->value_name("FILE"),
      "recording description (default: <trial>_description.yaml next to the recording)")(
      "set,s", po::value(&overrides)->value_name("KEY=VALUE")->composing(),
      "override a configuration value (see below)")(
      "driver", po::value(&driver_name)->value_name("NAME"),
      "SensorDriver plugin reading the recording (default csv)")(
      "plugin-path", po::value(&plugin_paths)->value_name("DIR")->composing(),
      "extra plugin directory (searched after $KINFUSE_PLUGIN_PATH)")(
      "quiet,q", po::bool_switch(&quiet), "no progress bar and no summary line");
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(opts).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "kinfuse run: " << e.what() << "\n\n";
    print_help(std::cerr, opts);
    return 2;
  }
  if (vm.count("help")) {
    print_help(std::cout, opts);
    return 0;
  }
  if (config.empty() || recording.empty() || out.empty()) {
    std::cerr << "kinfuse run: --config, --recording and --out are required\n\n";
    print_help(std::cerr, opts);
    return 2;
  }

  // Plugin search path: --plugin-path, then the topology's own plugin_paths.
  std::vector<fs::path> extra(plugin_paths.begin(), plugin_paths.end());
  {
    const core::Topology raw = core::parse_topology(core::load_config_file(config));
    for (const fs::path& p : raw.plugin_paths) {
      extra.push_back(p.is_relative() ? fs::path(config).parent_path() / p : p);
    }
  }
  core::PluginLoader loader(core::PluginLoader::default_search_paths(extra));

  // Open the source (header only), then assemble and check the chain before reading data.
  std::shared_ptr<SensorDriver> driver =
      loader.create<SensorDriver>(driver_name, RawParams{}, "sensor driver " + driver_name);
  driver->open(recording);
  core::TopologyRequest request;
  request.topology = config;
  request.recording = fs::path(recording);
  if (!description.empty()) request.description = fs::path(description);
  request.overrides = overrides;
  const core::Topology topology = core::assemble_topology(request, driver->recording_description());
  core::Chain chain(topology, driver->layout(), loader, recording);

  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  for (const char* suffix : {"_estimates.csv", ".mot", ".sto"}) {  // #13: never the input
    std::error_code ec;
    if (fs::equivalent(out + suffix, recording, ec)) {
      throw UsageError("--out " + out + " would overwrite the recording " + recording);
    }
  }
  core::EstimateOutputs outputs(out);

  ProgressLine progress(!quiet && ::isatty(STDERR_FILENO) != 0);
  core::RunOptions options;
  options.progress = [&](double t, std::size_t frames) { progress.update(t, frames); };
  core::RunSummary summary;
  try {
    summary = core::run_recording(chain, *driver, outputs, options);
  } catch (...) {
    progress.clear();
    throw;
  }
  progress.clear();
  if (summary.out_of_range_samples > 0 || summary.reinitialisations > 0) {  // #13: never silent
    std::fprintf(stderr,
                 "kinfuse run: warning: %zu samples beyond the sensor ranges (made missing), %zu "
                 "filter restarts after divergence (%zu samples), in %zu segments\n",
                 summary.out_of_range_samples, summary.reinitialisations,
                 summary.reinitialised_samples, summary.affected_segments);
  }
  if (!quiet) {
    std::printf(
        "%s: %zu samples, %.2f s of recording, %zu root switches, %zu no-load samples, "
        "%.3f s, real-time factor %.0f; wrote %s_estimates.csv, %s.mot, %s.sto\n",
        recording.c_str(), summary.samples, summary.duration_s, summary.root_switches,
        summary.no_load_samples, summary.wall_s, summary.realtime_factor, out.c_str(), out.c_str(),
        out.c_str());
  }
  return 0;
}

}  // namespace kinfuse::cli
