// Assembling a run: the one place that turns "this topology, this recording, these options" into
// a plugin loader, an opened sensor driver, a checked topology and a chain ready to run. Used by
// `kinfuse run`, `kinfuse compare`, and meant for `kinfuse calibrate` and the Python package;
// nothing here is tied to a command line.
//
// The rules it owns (each written only here):
//  * plugin search path (plugin_search_path()): $KINFUSE_PLUGIN_PATH, the topology's
//    `plugin_paths` (relative to the topology file), the caller's extra directories, then
//    <prefix>/lib/kinfuse/plugins; the first plugin of a name wins (PluginLoader).
//  * description precedence (choose_description()): exactly ONE recording description is used:
//    an explicit description file if given; else the description the driver carries (a driver
//    that generates or embeds one); else `<trial>_description.yaml` beside the recording; else
//    none. They are never merged: an explicit file REPLACES the one beside the recording.
//  * driver choice (choose_driver()): RunInputs::driver, else the `driver:` of the description
//    file, else of the topology, else `csv`; its parameters: the topology's, the description's
//    (same driver only), then RunInputs::driver_params, key by key.
//  * the single-IMU default: a topology of exactly one segment without an IMU source, run on a
//    recording with exactly one IMU source, gets that source (and a note saying so).
//  * the topology on its own: a source or joint point named by the topology file that the
//    description silently replaces, and that the recording lacks, is reported in the notes.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kinfuse/sensor_driver.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/loader.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core {

/// What a run is made of. Only `topology` is required.
struct RunInputs {
  std::filesystem::path topology;      ///< the topology file (configs/*.yaml)
  std::vector<std::string> overrides;  ///< "a.b.c=value" (`--set`), applied in order, last
  std::string recording;       ///< location handed to the driver's open() (a file; may be empty)
  std::string recording_name;  ///< the recording in messages; empty = `recording`
  std::optional<std::filesystem::path> description;  ///< explicit description file (replaces
                                                     ///< the one beside the recording)
  std::string description_text;  ///< explicit description as YAML text (e.g. from Python);
                                 ///< replaces every other, like `description`
  /// An already opened source (e.g. an in-memory driver): used instead of creating the driver
  /// by name, so `driver` and `driver_params` must be empty. May be null.
  std::shared_ptr<SensorDriver> source;
  std::string driver;                      ///< SensorDriver name; empty = from the configuration
  std::vector<std::string> driver_params;  ///< "KEY=VALUE" (`--driver-param`), applied in order
  std::vector<std::filesystem::path> plugin_paths;  ///< extra plugin directories
  bool build_chain = true;  ///< false: stop after the topology (e.g. for calibration)
};

/// Where the recording description of a run came from.
enum class DescriptionSource {
  kNone,      ///< no description
  kExplicit,  ///< RunInputs::description
  kText,      ///< RunInputs::description_text
  kDriver,    ///< the text the driver carries (SensorDriver::recording_description())
  kBeside,    ///< `<trial>_description.yaml` beside the recording
};

/// The description choose_description() picked.
struct ChosenDescription {
  DescriptionSource source = DescriptionSource::kNone;
  std::filesystem::path file;  ///< the file (kExplicit, kBeside)
  std::string text;            ///< the YAML text (kDriver, kText)
};

/// The description-precedence rule (see the file comment): explicit file, else the driver's own
/// text, else the file beside `recording`, else none. Throws DataError if an explicit file does
/// not exist.
ChosenDescription choose_description(const std::optional<std::filesystem::path>& explicit_file,
                                     std::string_view driver_description,
                                     const std::filesystem::path& recording);

/// The plugin search path of a run (see the file comment).
std::vector<std::filesystem::path> plugin_search_path(
    const Topology& topology, const std::vector<std::filesystem::path>& extra);

/// An assembled run, ready for run_recording(*chain, *driver, sink).
struct AssembledRun {
  std::unique_ptr<PluginLoader> loader;  ///< owns the plugin discovery
  std::shared_ptr<SensorDriver> driver;  ///< created and opened
  std::string driver_name;               ///< the driver chosen
  Topology topology;                     ///< merged, overridden and checked
  ChosenDescription description;         ///< which description was applied
  std::unique_ptr<Chain> chain;          ///< built (unless RunInputs::build_chain is false)
  /// Builds another chain like `chain`: the same topology, layout, loader and recording name
  /// (the passes of a smoothed run, offline.hpp, need their own filters). Set with `chain`;
  /// valid while `loader` lives.
  std::function<std::unique_ptr<Chain>()> make_chain;
  /// Notes for the user, one line each: shadowed plugins, dropped parameters, the single-IMU
  /// mapping, topology entries a description hid. Not errors.
  std::vector<std::string> notes;
};

/// Assembles a run: reads the topology once, builds the loader on plugin_search_path(), chooses
/// and creates the driver with its parameters, opens the recording, applies the one description
/// and the overrides, maps a single IMU, checks the topology (check_topology()), checks that
/// every segment's model and filter and the switching policy name plugins of the right kind
/// (DataError naming the segment, its file:line, the plugins of that kind and a "did you mean"),
/// and builds the chain. Throws DataError / ParameterError / LoaderError naming what is wrong.
AssembledRun assemble_run(const RunInputs& inputs);

/// Runs an assembled run to the end of `driver` (run.driver, or a wrapper of it such as the
/// input check's) into `sink`, as the topology's `mode:` says (Topology::smoothing): causal,
/// exactly run_recording(); offline or fixed_lag, run_recording_smoothed() with run.make_chain.
/// The smoother's notes (segments left causal, ...) are appended to `notes` (may be null).
RunSummary run_assembled(AssembledRun& run, SensorDriver& driver, OutputSink& sink,
                         const RunOptions& options = {}, std::vector<std::string>* notes = nullptr);

/// Checks that the plugins the topology names exist and are of the right kind (as
/// assemble_run() does before building the chain).
void check_plugin_names(const Topology& topology, const PluginLoader& loader);

}  // namespace kinfuse::core
