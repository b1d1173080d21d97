// kinfuse compare: score filter variants on recordings; tidy CSV, terminal table, HTML report.
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "cli_args.hpp"
#include "commands.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/eval/compare.hpp"
#include "kinfuse_core/eval/paper.hpp"
#include "kinfuse_core/eval/report.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::cli {

namespace po = boost::program_options;

namespace {

constexpr const char* kUsage =
    "usage: kinfuse compare --variant NAME=CONFIG[,key=value...] [--variant ...]\n"
    "                       --recording FILE[,key=value...] [--recording ...]\n"
    "                       --out DIR [--jobs N] [--markdown FILE] [--no-report]\n"
    "                       [--plugin-path DIR]...\n"
    "                       [--score-skip S] [--window S]\n\n"
    "Runs every variant over every recording through the chain engine (in parallel, one job per\n"
    "recording x variant), scores joint angles against <joint>_ref_angle_{flex,add,rot}_deg and\n"
    "segment orientations against <segment>_ref_q* (or <imu>_ref_q*) after removing one\n"
    "constant rotation, and writes DIR/metrics.csv, DIR/cost.csv, DIR/report.html and, for\n"
    "recordings with insoles, DIR/<recording>_events.csv (heel strikes and toe-offs).\n\n"
    "A variant is a topology file plus overrides, comma separated (commas inside [...] do not\n"
    "split), with the keys of `kinfuse run --set` (listed below; segments.*.filter = *.filter).\n"
    "Recording overrides (after FILE) apply to every variant on that recording, e.g. to map a\n"
    "single-IMU recording onto configs/single_segment.yaml: --recording tstick.csv,*.imu=stick\n"
    "(a recording with exactly one IMU source is mapped onto a one-segment topology by itself).\n"
    "Per recording also: description=FILE (replaces <trial>_description.yaml beside it, e.g. a\n"
    "calibration), driver.name=NAME and driver.params.KEY=VALUE (its sensor driver). A\n"
    "generator driver reads no file: --recording ,driver.name=NAME (named NAME in the outputs).\n\n"
    "examples:\n"
    "  kinfuse compare --variant model_ekf=configs/lower_body_7.yaml \\\n"
    "      --variant mekf=configs/lower_body_7.yaml,*.filter=mekf \\\n"
    "      --recording sim/treadmill_4kmh_s1.csv --out out/compare\n"
    "  kinfuse compare --variant ekf=configs/single_segment.yaml \\\n"
    "      --recording ../shared/data/broad/02_undisturbed_slow_rotation_B.csv,*.imu=imu \\\n"
    "      --out out/broad --markdown out/broad/table.md\n\n"
    "If every run fails, nothing in DIR is written or replaced (exit 1 with the runs' errors).\n"
    "Environment: KINFUSE_GNUPLOT = the gnuplot executable (default gnuplot on PATH);\n"
    "KINFUSE_GNUPLOT_TIMEOUT = seconds one gnuplot call may take before it is killed\n"
    "(default 120); a report that fails is skipped with its error (metrics.csv and cost.csv\n"
    "are still written) and compare exits 1.\n\n";

}  // namespace

int cmd_compare(int argc, char** argv) {
  std::vector<std::string> variant_texts, recording_texts;
  std::string out_dir, markdown;
  unsigned jobs = 0;
  double skip = 2.0;
  bool no_report = false;
  std::string title = "kinfuse compare";
  std::vector<std::string> driver_params, plugin_paths;
  std::string driver_name;
  po::options_description opts(std::string(kUsage) + "override keys:\n" + core::override_help() +
                               "\noptions");
  opts.add_options()("help,h", "show this help")(
      "driver", po::value(&driver_name)->value_name("NAME"),
      "SensorDriver for every recording (default: the description's or topology's driver:, "
      "else csv; a recording's driver.name=... wins)")(
      "driver-param", po::value(&driver_params)->value_name("KEY=VALUE")->composing(),
      "a driver parameter for every recording (repeatable)")(
      "plugin-path", po::value(&plugin_paths)->value_name("DIR")->composing(), kPluginPathHelp)(
      "variant,v", po::value(&variant_texts)->composing(),
      "NAME=CONFIG[,key=value...]: a topology file and overrides (repeatable)")(
      "recording,r", po::value(&recording_texts)->composing(),
      "FILE[,key=value...]: a recording CSV and overrides for it (repeatable)")(
      "out,o", po::value(&out_dir), "output directory (created if missing)")(
      "jobs,j", po::value(&jobs)->default_value(0),
      "worker threads (0 = all cores); each job owns its own loader and chain")(
      "markdown", po::value(&markdown),
      "also write the summary tables (and the comparison with the paper) as Markdown to FILE "
      "('-' = stdout)")("alignment-skip", po::value(&skip)->default_value(2.0),
                        "seconds at the start left out when estimating the constant rotation "
                        "between reference world and Earth frame")(
      "title", po::value(&title)->default_value(title), "title of the HTML report")(
      "no-report", po::bool_switch(&no_report), "do not write report.html (no gnuplot needed)");
  // Scoring options (h6): kept apart from the shared option block above.
  double score_skip = 0.0, window_s = 60.0;
  po::options_description scoring("scoring");
  scoring.add_options()("score-skip", po::value(&score_skip)->default_value(0.0),
                        "seconds at the start of every trial left out of all scores (the "
                        "windows then count from there)")(
      "window", po::value(&window_s)->default_value(60.0),
      "length of the error windows in seconds (every window of the trial is scored)");
  opts.add(scoring);
  po::variables_map vm;
  const Command command(
      "compare", opts, [](std::ostream& os, const po::options_description& o) { os << o << "\n"; });
  if (const auto exit_code = command.parse(argc, argv, vm)) return *exit_code;
  if (variant_texts.empty() || recording_texts.empty() || out_dir.empty()) {
    return command.usage_error("--variant, --recording and --out are required");
  }
  std::vector<core::eval::VariantSpec> variants;
  std::vector<core::eval::RecordingSpec> recordings;
  try {
    for (const auto& t : variant_texts) variants.push_back(core::eval::parse_variant(t));
    for (const auto& t : recording_texts) recordings.push_back(core::eval::parse_recording(t));
    // --driver / --driver-param: before each recording's own overrides, which may replace them.
    std::vector<std::string> driver_overrides;
    if (!driver_name.empty()) driver_overrides.push_back("driver.name=" + driver_name);
    for (const auto& p : driver_params) {
      if (p.find('=') == std::string::npos)
        throw DataError("--driver-param '" + p + "': expected KEY=VALUE");
      driver_overrides.push_back("driver.params." + p);
    }
    for (auto& r : recordings)
      r.overrides.insert(r.overrides.begin(), driver_overrides.begin(), driver_overrides.end());
  } catch (const Error& e) {
    std::cerr << "kinfuse compare: " << e.what() << "\n";
    return 2;
  }
  // #13: "-1" reads as 4294967295 into an unsigned; a NaN skip poisons the alignment.
  if (jobs > 4096 || !std::isfinite(skip) || skip < 0.0) {
    std::cerr << "kinfuse compare: "
              << (jobs > 4096 ? "--jobs must be 0..4096"
                              : "--alignment-skip must be a finite number of seconds >= 0")
              << "\n";
    return 2;
  }
  for (std::size_t i = 0; i < variants.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (variants[k].name == variants[i].name) {
        std::cerr << "kinfuse compare: two variants are named '" << variants[i].name << "'\n";
        return 2;
      }
  for (std::size_t i = 0; i < recordings.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (recordings[k].name == recordings[i].name) {
        std::cerr << "kinfuse compare: two recordings are named '" << recordings[i].name << "' ("
                  << recordings[k].path << ", " << recordings[i].path << ")\n";
        return 2;
      }
  // The report's gnuplot and its time limit (#13: a hanging gnuplot hung compare forever).
  std::string gnuplot = "gnuplot";
  double gnuplot_timeout_s = 120.0;
  if (const char* g = std::getenv("KINFUSE_GNUPLOT"); g && *g) gnuplot = g;
  if (const char* t = std::getenv("KINFUSE_GNUPLOT_TIMEOUT"); t && *t) {
    char* end = nullptr;
    gnuplot_timeout_s = std::strtod(t, &end);
    if (end == t || *end != '\0' || !std::isfinite(gnuplot_timeout_s) || gnuplot_timeout_s <= 0) {
      std::cerr << "kinfuse compare: KINFUSE_GNUPLOT_TIMEOUT='" << t
                << "': expected a finite number of seconds > 0\n";
      return 2;
    }
  }
  core::eval::CompareOptions options;
  options.jobs = jobs;
  options.alignment_skip_s = skip;
  options.score_skip_s = score_skip;
  options.plugin_paths.assign(plugin_paths.begin(), plugin_paths.end());
  options.window_s = window_s;
  if (!(window_s > 0.0) || !(score_skip >= 0.0)) {
    std::cerr << "kinfuse compare: --window must be > 0 and --score-skip >= 0 (got " << window_s
              << ", " << score_skip << ")\n";
    return 2;
  }
  const std::size_t total = variants.size() * recordings.size();
  std::size_t done = 0;
  options.on_done = [&](const core::eval::TrialResult& r) {
    std::cerr << core::eval::progress_line(r, ++done, total);
  };
  const auto results = core::eval::run_compare(variants, recordings, options);
  int failed = 0;
  for (const auto& r : results) failed += r.error.empty() ? 0 : 1;
  // #13: a compare in which every run failed has nothing to report; it must not replace the
  // outputs of an earlier compare in DIR with header-only files.
  if (!results.empty() && failed == static_cast<int>(results.size())) {
    std::cerr << "kinfuse compare: all " << total << " runs failed; nothing written to " << out_dir
              << ":\n";
    for (const auto& r : results)
      std::cerr << "  " << r.recording << " x " << r.variant << ": " << r.error << "\n";
    return 1;
  }
  std::filesystem::create_directories(out_dir);

  const std::filesystem::path dir(out_dir);
  core::eval::write_metrics_csv(dir / "metrics.csv", results);
  core::eval::write_cost_csv(dir / "cost.csv", results);
  core::eval::write_events_csvs(dir, results);
  for (const auto& r : results)
    for (const auto& w : r.warnings)
      std::cerr << "warning: " << r.recording << " x " << r.variant << ": " << w << "\n";
  std::cout << core::eval::format_summary_table(results);
  const std::string paper_md = core::eval::format_paper_comparison_markdown(results);
  if (!markdown.empty()) {
    const std::string md = core::eval::format_summary_markdown(results) + paper_md;
    if (markdown == "-") {
      std::cout << md;
    } else {
      std::ofstream out(markdown);
      out << md;
      if (!out) throw DataError("cannot write " + markdown);
    }
  }
  if (!no_report) {
    core::eval::ReportOptions ro;
    ro.title = title;
    std::string cmd = "kinfuse compare";
    for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
    ro.command_line = cmd;
    ro.gnuplot = gnuplot;
    ro.gnuplot_timeout_s = gnuplot_timeout_s;
    try {
      const auto rs = core::eval::write_html_report(dir / "report.html", results, ro);
      std::cerr << "wrote " << (dir / "report.html").string() << " (" << rs.figures << " figures), "
                << (dir / "metrics.csv").string() << ", " << (dir / "cost.csv").string() << "\n";
    } catch (const DataError& e) {
      std::cerr << "kinfuse compare: report skipped: " << e.what() << "\n"
                << "kinfuse compare: wrote " << (dir / "metrics.csv").string() << ", "
                << (dir / "cost.csv").string() << " (no report.html)\n";
      if (!failed) return 1;
    }
  }
  if (failed) {
    std::cerr << "kinfuse compare: " << failed << " of " << total << " runs failed\n";
    return 1;
  }
  return 0;
}

}  // namespace kinfuse::cli
