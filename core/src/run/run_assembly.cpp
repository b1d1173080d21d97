// Assembling a run: topology, description precedence, plugin paths, loader, driver, chain
// (run_assembly.hpp).
#include "kinfuse_core/run_assembly.hpp"

#include <algorithm>
#include <system_error>

#include "kinfuse/errors.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/file_recording.hpp"
#include "kinfuse_core/input_checks.hpp"
#include "kinfuse_core/offline.hpp"
#include "kinfuse_core/output_guard.hpp"

namespace kinfuse::core {
namespace {

std::string where_of(const std::string& where) {
  return where.empty() ? "" : " (" + where + ")";
}

bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

void add_note(std::vector<std::string>& notes, const std::string& note) {
  if (!contains(notes, note)) notes.push_back(note);
}

/// The notes, appended to an error message.
std::string with_notes(const std::vector<std::string>& notes) {
  std::string out;
  for (const auto& n : notes) out += "\n  note: " + n;
  return out;
}

void apply_chosen(Topology& t, const ChosenDescription& d) {
  switch (d.source) {
    case DescriptionSource::kExplicit:
    case DescriptionSource::kBeside:
      apply_description_file(t, d.file);
      return;
    case DescriptionSource::kDriver:
      apply_description(t, parse_config_text(d.text, "<description of the sensor driver>"));
      return;
    case DescriptionSource::kText:
      apply_description(t, parse_config_text(d.text, "<recording description>"));
      return;
    case DescriptionSource::kNone:
      return;
  }
}

/// `--driver NAME` and `--driver-param KEY=VALUE` as the overrides `driver.name=NAME` and
/// `driver.params.KEY=VALUE` (so they follow the topology's and description's `driver:`).
void apply_driver_inputs(Topology& t, const RunInputs& in) {
  if (!in.driver.empty()) apply_override(t, parse_override("driver.name=" + in.driver));
  for (const std::string& text : in.driver_params) {
    if (text.find('=') == std::string::npos) {
      throw DataError("--driver-param '" + text + "': expected KEY=VALUE");
    }
    apply_override(t, parse_override("driver.params." + text));
  }
}

/// A topology of one segment without an IMU source, on a recording with one IMU: map it.
void map_single_imu(Topology& t, const RecordingLayout& layout, const std::string& recording,
                    std::vector<std::string>& notes) {
  if (t.segments.size() != 1 || !t.segments[0].imu.empty() || layout.imu_sources.size() != 1) {
    return;
  }
  t.segments[0].imu = layout.imu_sources[0];
  notes.push_back("segment '" + t.segments[0].name + "'" + where_of(t.segments[0].where) +
                  " has no IMU source: it is fed by the only IMU source of " +
                  (recording.empty() ? std::string("the recording") : recording) + ", '" +
                  layout.imu_sources[0] + "' (as --set " + t.segments[0].name +
                  ".imu=" + layout.imu_sources[0] + ")");
}

/// A segment model or filter changed away from the topology file's (by the description or
/// `--set`) keeps the parameters both plugins declare (a model's q_si and points; a filter's
/// acc_noise from model_ekf to gravity_ekf) but not those only the old plugin declares (e.g. the
/// foot's `origin` when a root foot becomes `rigid`, model_ekf's `quat_process_noise` when the
/// filter becomes mekf): they are dropped, with a note, instead of failing as unknown parameters
/// of the new plugin. A key neither declares is left for the new plugin to report.
void drop_foreign_params(Topology& t, const Topology& file, PluginLoader& loader,
                         std::string SegmentSpec::*plugin, RawParams SegmentSpec::*params,
                         PluginKind kind, const char* what, std::vector<std::string>& notes) {
  auto kind_is = [&](const std::string& name) {
    for (const auto& d : loader.plugins()) {
      if (d.name == name) return d.kind == kind;
    }
    return false;
  };
  auto declares = [](const std::vector<ParamSpec>& specs, const std::string& key) {
    return std::any_of(specs.begin(), specs.end(),
                       [&](const ParamSpec& p) { return p.name == key; });
  };
  for (std::size_t i = 0; i < t.segments.size() && i < file.segments.size(); ++i) {
    SegmentSpec& s = t.segments[i];
    const std::string& now = s.*plugin;
    const std::string& before = file.segments[i].*plugin;
    if (now == before || before.empty() || (s.*params).empty()) continue;
    if (!kind_is(now) || !kind_is(before)) continue;  // check_plugin_names() reports it
    const auto new_specs = loader.parameters(now);
    const auto old_specs = loader.parameters(before);
    std::string dropped;
    RawParams kept;
    for (auto& [key, value] : s.*params) {
      if (!declares(new_specs, key) && declares(old_specs, key)) {
        dropped += (dropped.empty() ? "" : ", ") + key;
      } else {
        kept.emplace_back(key, value);
      }
    }
    if (dropped.empty()) continue;
    s.*params = std::move(kept);
    notes.push_back("segment '" + s.name + "'" + where_of(s.where) + ": " + what + " " + before +
                    " replaced by " + now + "; the " + before + " parameters it does not have (" +
                    dropped + ") are dropped");
  }
}

/// Opens the driver at `recording`. Without a recording the driver is opened with the empty
/// location (a generator streams its data); a file driver's refusal names the location first
/// (": cannot open ..."), and is then reported as the missing recording it is.
void open_driver(SensorDriver& driver, const std::string& recording) {
  if (!recording.empty()) {
    driver.open(recording);
    return;
  }
  try {
    driver.open(recording);
  } catch (const DataError& e) {
    const std::string what = e.what();
    if (what.rfind(": ", 0) != 0) throw;
    throw DataError("no --recording given, and the driver needs a file (" + what.substr(2) +
                    "); only a generator driver runs without one");
  }
}

const RawValue* param_of(const RawParams& params, std::string_view key) {
  for (const auto& [k, v] : params) {
    if (k == key) return &v;
  }
  return nullptr;
}

/// The topology file on its own: a source or joint point it names that the description
/// replaced and the recording lacks would surface only on recordings without that description.
void report_hidden_typos(const Topology& t, const Topology& file, const RecordingLayout& layout,
                         const std::string& recording, std::vector<std::string>& notes) {
  const std::string rec = recording.empty() ? std::string("the recording") : recording;
  for (std::size_t i = 0; i < t.segments.size() && i < file.segments.size(); ++i) {
    const SegmentSpec& s = t.segments[i];
    const SegmentSpec& f = file.segments[i];
    const std::string seg = "segment '" + f.name + "'" + where_of(f.where);
    if (!f.imu.empty() && f.imu != s.imu && !contains(layout.imu_sources, f.imu)) {
      notes.push_back(seg + ": the topology file names IMU source '" + f.imu + "', which " + rec +
                      " does not have; the recording description replaces it with '" + s.imu +
                      "' (without that description the topology fails)");
    }
    if (!f.insole.empty() && f.insole != s.insole && !contains(layout.insole_sources, f.insole)) {
      notes.push_back(seg + ": the topology file names insole source '" + f.insole + "', which " +
                      rec + " does not have; the recording description replaces it with '" +
                      s.insole + "' (without that description the topology fails)");
    }
    const RawValue* file_points = param_of(f.model_params, "points");
    const RawValue* points = param_of(s.model_params, "points");
    if (file_points == nullptr || file_points->kind != RawValue::Kind::kMap ||
        points == file_points) {
      continue;
    }
    for (const JointSpec& j : file.joints) {
      if (j.proximal != f.name && j.distal != f.name) continue;
      if (find_child(*file_points, j.name) == nullptr) {
        notes.push_back(seg + ": joint '" + j.name + "'" + where_of(j.where) +
                        " has no point in the topology file's points (" + file_points->where +
                        "); only the recording description gives it (without that description "
                        "the topology fails)");
      }
    }
  }
}

void check_plugin(const PluginLoader& loader, const std::string& name, PluginKind kind,
                  const std::string& who) {
  for (const auto& d : loader.plugins()) {
    if (d.name != name) continue;
    if (d.kind == kind) return;
    throw DataError(who + ": '" + name + "' is a " + to_string(d.kind) + ", not a " +
                    to_string(kind) + " (" + loader.not_found_message(name, kind) + ")");
  }
  throw DataError(who + ": " + loader.not_found_message(name, kind));
}

}  // namespace

std::optional<std::filesystem::path> description_next_to(const std::filesystem::path& recording) {
  std::filesystem::path p =
      recording.parent_path() / (recording.stem().string() + "_description.yaml");
  std::error_code ec;
  if (std::filesystem::is_regular_file(p, ec)) return p;
  return std::nullopt;
}

ChosenDescription choose_description(const std::optional<std::filesystem::path>& explicit_file,
                                     std::string_view driver_description,
                                     const std::filesystem::path& recording) {
  ChosenDescription out;
  if (explicit_file) {
    if (const std::string kind = not_a_regular_file(*explicit_file); !kind.empty()) {
      throw DataError(explicit_file->string() + ": the recording description " + kind);
    }
    out.source = DescriptionSource::kExplicit;
    out.file = *explicit_file;
  } else if (!driver_description.empty()) {
    out.source = DescriptionSource::kDriver;
    out.text = std::string(driver_description);
  } else if (!recording.empty()) {
    if (auto beside = description_next_to(recording)) {
      out.source = DescriptionSource::kBeside;
      out.file = *beside;
    }
  }
  return out;
}

std::vector<std::filesystem::path> plugin_search_path(
    const Topology& topology, const std::vector<std::filesystem::path>& extra) {
  std::vector<std::filesystem::path> dirs = topology.plugin_paths;  // resolved by read_topology
  dirs.insert(dirs.end(), extra.begin(), extra.end());
  return PluginLoader::default_search_paths(dirs);
}

Topology assemble_topology(const TopologyRequest& request, std::string_view driver_description) {
  Topology t = read_topology(request.topology);
  apply_chosen(t, choose_description(request.description, driver_description,
                                     request.recording.value_or(std::filesystem::path())));
  for (const std::string& text : request.overrides) apply_override(t, parse_override(text));
  check_topology(t);
  return t;
}

void check_plugin_names(const Topology& t, const PluginLoader& loader) {
  for (const SegmentSpec& s : t.segments) {
    const std::string seg = "segment '" + s.name + "'" + where_of(s.where);
    auto given_at = [&](const std::string& where) {
      return where.empty() || where == s.where ? std::string() : " given at " + where;
    };
    check_plugin(loader, s.model, PluginKind::kSegmentModel,
                 seg + ", model" + given_at(s.model_where));
    check_plugin(loader, s.filter, PluginKind::kFilter,
                 seg + ", filter" + given_at(s.filter_where));
  }
  check_plugin(loader, t.switching.policy, PluginKind::kSwitchingPolicy,
               "switching policy" + where_of(t.switching.where));
}

AssembledRun assemble_run(const RunInputs& in) {
  AssembledRun run;
  const Topology file = read_topology(in.topology);  // the one parse of the topology file
  run.loader = std::make_unique<PluginLoader>(plugin_search_path(file, in.plugin_paths));
  for (const auto& line : run.loader->shadowed()) add_note(run.notes, line);
  for (const auto& note : file.notes) {
    if (note.find("plugin_paths directory") != std::string::npos) add_note(run.notes, note);
  }

  // The driver first (the description it carries, if any, decides the precedence below). Its
  // name and parameters: topology, the description file (explicit or beside the recording: it
  // may name the driver), the overrides, then --driver / --driver-param.
  const std::filesystem::path recording(in.recording);
  if (in.description && !in.description_text.empty()) {
    throw UsageError("a run takes one recording description: a file or a text, not both");
  }
  auto chosen = [&](std::string_view driver_description) {
    if (in.description_text.empty()) {
      return choose_description(in.description, driver_description, recording);
    }
    ChosenDescription d;
    d.source = DescriptionSource::kText;
    d.text = in.description_text;
    return d;
  };
  Topology with_file = file;
  apply_chosen(with_file, chosen({}));
  for (const std::string& text : in.overrides) apply_override(with_file, parse_override(text));
  apply_driver_inputs(with_file, in);
  for (const auto& note : with_file.notes) {
    if (note.find("sensor driver") != std::string::npos) add_note(run.notes, note);
  }
  const DriverSpec& driver = with_file.driver;
  if (in.source) {
    if (!in.driver.empty() || !in.driver_params.empty()) {
      throw UsageError("a run with its own opened source takes no --driver or --driver-param");
    }
    run.driver_name = "<caller's source>";
    run.driver = in.source;
  } else {
    run.driver_name =
        driver.name.empty() ? driver_by_content(in.recording, *run.loader) : driver.name;
    check_plugin(*run.loader, run.driver_name, PluginKind::kSensorDriver,
                 "sensor driver" + where_of(driver.where));
    run.driver = run.loader->create<SensorDriver>(
        run.driver_name, driver.params,
        "sensor driver " + run.driver_name + where_of(driver.where));
    select_sources(*run.driver, run.driver_name, description_sources(chosen({})));
    refuse_file_for_generator(*run.driver, run.driver_name, in.recording);
    open_driver(*run.driver, in.recording);
    for (const auto& note : file_recording_notes(*run.driver)) add_note(run.notes, note);
  }
  const RecordingLayout& layout = run.driver->layout();

  // The topology: the file, ONE description, the overrides, the driver options.
  run.description = chosen(run.driver->recording_description());
  Topology t = file;
  apply_chosen(t, run.description);
  for (const std::string& text : in.overrides) apply_override(t, parse_override(text));
  apply_driver_inputs(t, in);
  // From here on an error carries the notes gathered so far (a dropped parameter explains a
  // missing one: `--set switching.policy=fixed` then lacks fixed's `root`).
  try {
    map_single_imu(t, layout, in.recording, run.notes);
    for (const auto& note : t.notes) add_note(run.notes, note);
    check_topology(t);
    report_hidden_typos(t, file, layout, in.recording, run.notes);
    check_plugin_names(t, *run.loader);
    drop_foreign_params(t, file, *run.loader, &SegmentSpec::model, &SegmentSpec::model_params,
                        PluginKind::kSegmentModel, "model", run.notes);
    drop_foreign_params(t, file, *run.loader, &SegmentSpec::filter, &SegmentSpec::filter_params,
                        PluginKind::kFilter, "filter", run.notes);
    check_file_quantities(t, *run.driver, *run.loader);
    for (const std::string& n : hinge_capability_notes(t, *run.loader)) add_note(run.notes, n);
    run.topology = std::move(t);
    if (in.build_chain) {
      const std::string& name = in.recording_name.empty() ? in.recording : in.recording_name;
      run.chain = std::make_unique<Chain>(run.topology, layout, *run.loader,
                                          name.empty() ? "recording" : name);
      // Copies (the AssembledRun is moved around); the loader is owned through a pointer.
      run.make_chain = [topology = run.topology, layout_copy = layout, loader = run.loader.get(),
                        chain_name = name.empty() ? std::string("recording") : name] {
        return std::make_unique<Chain>(topology, layout_copy, *loader, chain_name);
      };
      for (const std::string& n : run.chain->fallback_notes()) add_note(run.notes, n);
    }
  } catch (const ParameterError& e) {
    if (run.notes.empty()) throw;
    throw ParameterError(e.key(), e.what() + with_notes(run.notes));
  } catch (const DataError& e) {
    if (run.notes.empty()) throw;
    throw DataError(e.what() + with_notes(run.notes));
  }
  return run;
}

RunSummary run_assembled(AssembledRun& run, SensorDriver& driver, OutputSink& sink,
                         const RunOptions& options, std::vector<std::string>* notes) {
  if (!run.chain) throw UsageError("run_assembled: the run was assembled without a chain");
  const SmoothingOptions& smoothing = run.topology.smoothing;
  if (smoothing.mode == EstimationMode::kCausal) {
    return run_recording(*run.chain, driver, sink, options);
  }
  std::vector<std::string> smoother_notes;
  const RunSummary summary = run_recording_smoothed(*run.chain, run.make_chain, driver, sink,
                                                    options, smoothing, &smoother_notes);
  if (notes != nullptr) notes->insert(notes->end(), smoother_notes.begin(), smoother_notes.end());
  return summary;
}

}  // namespace kinfuse::core
