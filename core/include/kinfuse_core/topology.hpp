// Chain topologies: the configuration of a kinematic chain (segments joined at joints), the
// recording description that maps a recording's sources onto it, command-line overrides, and the
// structural checks that reject a broken chain before any data is read.
//
// File schemas (configs/*.yaml and `<trial>_description.yaml`) are documented in
// docs/configuration.md. Every parsed entry keeps its origin (`where`, "file:line:column") so
// that every error names the offending entry and its place in the file.
//
// Precedence when a run is assembled (lowest first): the topology file; its optional
// `recording:` section; ONE recording description (chosen by choose_description() in
// run_assembly.hpp: an explicit file replaces the one beside the recording, never merged);
// `--set` overrides.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinfuse/kinematics.hpp"
#include "kinfuse/params.hpp"
#include "kinfuse/types.hpp"
#include "kinfuse_core/config.hpp"
#include "kinfuse_core/smoothing_options.hpp"

namespace kinfuse::core {

/// How the initial headings of the segments are chosen at start-up (eqs 12-13).
enum class HeadingPolicy {
  /// Each segment its own eq 13 from its own still accelerometer and magnetometer means: its
  /// Earth X axis follows the field it sees. In an inhomogeneous field the segments' Earth
  /// frames differ in heading by the local field deviation, which shows up directly as an
  /// error of the relative heading (joint axial rotation / ab-adduction) at start-up.
  kPerSegment,
  /// One heading for the whole chain: every segment's forward axis is assumed to point the same
  /// way at start-up (standing still, all segments facing forward; parallel hinges). The forward
  /// axis is the segment X axis projected on the horizontal plane, or the Z axis if Z is the
  /// more horizontal of the two over all segments (e.g. a pendulum hanging along X). That
  /// direction gets the magnetic heading the reference segment (the first root candidate) gets
  /// from eq 13. Each
  /// filter's Earth field B_E is then q(0) S_B(0) q(0)* from its own field (eq 12), so a locally
  /// disturbed field does not tilt the initial relative headings; it only changes that
  /// segment's B_E.
  kCommon,
};

/// "per_segment" / "common".
const char* to_string(HeadingPolicy policy);

/// The clinical sign preset of a joint (method notes section 1; kinfuse::ClinicalSigns).
enum class AnglePreset {
  kHipRight,    ///< flexion +, adduction +, internal rotation +
  kHipLeft,     ///< flexion +, adduction + (mirrored), internal rotation + (mirrored)
  kKneeRight,   ///< knee flexion + (Cardan Z negated), right-side ab/adduction and rotation
  kKneeLeft,    ///< knee flexion +, left side mirrored
  kAnkleRight,  ///< dorsiflexion +, right side
  kAnkleLeft,   ///< dorsiflexion +, left side mirrored
  kGeneric,     ///< the plain Cardan Z-X-Y angles of R_prox^T R_dist, no sign changes
};

/// Parses "hip_right", ..., "generic"; returns false on anything else.
bool parse_angle_preset(std::string_view text, AnglePreset* preset);
/// The configuration name of a preset.
const char* to_string(AnglePreset preset);
/// The signs applied to the Cardan Z-X-Y angles for a preset.
ClinicalSigns clinical_signs(AnglePreset preset);

/// One segment of a topology, as configured (plugin parameters still raw).
struct SegmentSpec {
  std::string name;         ///< unique segment name, e.g. "r_shank"
  std::string imu;          ///< IMU source in the recording (columns `<imu>_gyr_x_rad_s` ...)
  std::string insole;       ///< insole source feeding this segment's contact; empty = none
  bool root = false;        ///< may act as root of the chain
  std::string model;        ///< SegmentModel plugin name: rigid | foot | pivot | ...
  RawParams model_params;   ///< that plugin's parameters (q_si, points, ...)
  std::string filter;       ///< Filter plugin name: model_ekf | gravity_ekf | ...
  RawParams filter_params;  ///< that plugin's parameters
  /// `magnetometer:` "" or "use" (default): the filter gets the magnetometer; "off": the engine
  /// withholds it after start-up (it is still averaged for eqs 12-13), so the segment's heading
  /// comes from the gyroscope and the joint constraints; "auto": the engine hands it on only
  /// while the field agrees with the trusted segments' (docs/joint_constraints.md section 3).
  std::string magnetometer;
  std::string where;         ///< origin of the entry, "file:line:column"
  std::string model_where;   ///< origin of the `model:` value (file:line, or the --set), if any
  std::string filter_where;  ///< origin of the `filter:` value, if any
};

/// One joint: the shared attachment point of two segments. Its centre is the point named like
/// the joint in both segments' models.
struct JointSpec {
  std::string name;                            ///< unique joint name, e.g. "r_knee"
  std::string proximal;                        ///< segment name
  std::string distal;                          ///< segment name
  AnglePreset angles = AnglePreset::kGeneric;  ///< clinical sign preset
  /// Kinematic constraint between the two segments (docs/joint_constraints.md): "none" (the
  /// paper: coupled only through the joint acceleration, eqs 8-11), "hinge" (one axis, given in
  /// both segment frames, corrects the relative heading) or "spherical" (joint centre only:
  /// nothing beyond the acceleration hand-on). A hinge corrects the filters that have the SDK
  /// capability OrientationCorrectable; between two filters without it, it only reports.
  std::string constraint = "none";
  RawParams constraint_params;   ///< the constraint's parameters (joint_constraint_specs())
  std::string constraint_where;  ///< origin of the `constraint:` value
  std::string where;             ///< origin of the entry
};

/// The `startup:` section.
struct StartupSpec {
  double still_seconds = 1.0;  ///< length of the initial still period averaged for eqs 12-13, s
  HeadingPolicy heading = HeadingPolicy::kPerSegment;  ///< see HeadingPolicy
  std::string where;
};

/// The `heading_gauge:` section (docs/joint_constraints.md, "The heading gauge"). Without an
/// absolute heading reference the chain's common heading is a gauge: corrections that are each
/// relative (the joint acceleration handed on, the hinges) can still turn the whole body where
/// their model errors do not cancel. `mode: gyro` turns every segment back by the mean over the
/// segments of what their filters moved the heading beyond their gyroscope's integration, so
/// the common heading drifts at the rate of gyro integration while the relative headings stay
/// the chain's. Every filter must then have the SDK capability HeadingShiftable.
struct HeadingGaugeSpec {
  bool gyro = false;      ///< `mode: gyro` (true) | `none` (false, the default and the paper)
  double interval = 0.1;  ///< s: the accumulated mean is turned back this often
  std::string where;
};

/// The `driver:` section of a topology or recording description: which SensorDriver reads the
/// recording, and its parameters (`kinfuse plugins show NAME`). Command-line `--driver` and
/// `--driver-param` come on top (run_assembly.hpp).
struct DriverSpec {
  std::string name;   ///< SensorDriver plugin name; empty = not chosen here (csv by default)
  RawParams params;   ///< its parameters
  std::string where;  ///< origin of the name
};

/// What kind of value a segment key holds.
enum class SegmentKeyType {
  kText,    ///< a name (imu, insole, model, filter)
  kBool,    ///< true / false (root), read by the SDK's parameter parser
  kParams,  ///< a map of plugin parameters (model_params, filter_params)
};

/// One key of a segment entry (besides `name`).
struct SegmentKey {
  std::string_view name;  ///< as written in YAML and in `--set <segment>.KEY`
  SegmentKeyType type;
  std::string_view help;  ///< one line for `--help` and messages
};

/// The keys of a segment entry, in documentation order: the one table that drives parsing,
/// description merging, `--set` overrides, the unknown-key errors and override_help().
const std::vector<SegmentKey>& segment_keys();

/// The `--set` help text (one line per key, from segment_keys() and the other sections), for
/// `kinfuse run --help` and `kinfuse compare --help`.
std::string override_help();

/// The `switching:` section.
struct SwitchingSpec {
  std::string policy = "fixed";  ///< SwitchingPolicy plugin name
  RawParams params;              ///< its parameters
  std::string where;
};

/// A chain topology (parsed, not yet checked against plugins or a recording).
struct Topology {
  std::string name;                                 ///< `name:`
  std::string description;                          ///< `description:`
  std::vector<std::filesystem::path> plugin_paths;  ///< extra plugin directories (resolved
                                                    ///< relative to the topology file)
  DriverSpec driver;                                ///< `driver:` (topology, then description)
  StartupSpec startup;
  HeadingGaugeSpec heading_gauge;
  SwitchingSpec switching;
  /// `mode:` (causal | offline | fixed_lag) and `lag_s:`: how a run of a whole recording uses
  /// it (run_recording_smoothed(), offline.hpp). Anything that streams stays causal.
  SmoothingOptions smoothing;
  std::string smoothing_where;        ///< origin of `mode:` / `lag_s:` (file:line, or the --set)
  std::vector<SegmentSpec> segments;  ///< configuration order
  std::vector<JointSpec> joints;      ///< configuration order
  /// `filter_defaults:` parameters per Filter plugin name, applied beneath each segment's own
  /// `filter_params` (a segment's key wins); a segment whose filter is another plugin ignores
  /// them, so `--set '*.filter=mekf'` works on a topology tuned for model_ekf.
  std::vector<std::pair<std::string, RawParams>> filter_defaults;
  double body_height_m = kMissing;  ///< from the recording description, NaN if unknown
  double body_mass_kg = kMissing;   ///< from the recording description, NaN if unknown
  std::string reference_world;      ///< free text from the recording description
  std::string where;                ///< the file it came from
  /// Things the user should know that are not errors (parameters of a replaced policy or driver
  /// dropped, a default mapping applied, a topology entry a description hid): one line each.
  std::vector<std::string> notes;

  /// Index of segment `name`, or -1.
  int find_segment(std::string_view name) const;
  /// Index of joint `name`, or -1.
  int find_joint(std::string_view name) const;
  /// Body weight in N (mass * 9.81), NaN if the mass is unknown.
  double body_weight_n() const;
  /// The parameters the filter of `segment` is built with: the filter_defaults of its plugin,
  /// then its own filter_params over them.
  RawParams filter_params_of(const SegmentSpec& segment) const;
};

/// Parses a `kinfuse_topology: 1` tree (load_config_file). Checks the schema (known keys, types,
/// required fields) and throws DataError naming the entry and its file:line. The `recording:`
/// section, if present, is applied (apply_description). Does not check the graph: see
/// check_topology().
Topology parse_topology(const RawValue& root);

/// Reads and parses a topology file (once): `where` is the file, relative `plugin_paths` are
/// resolved against its folder. No graph checks (an IMU source may still come later).
Topology read_topology(const std::filesystem::path& path);

/// read_topology(), then check_topology().
Topology load_topology(const std::filesystem::path& path);

/// Merges a recording description (`kinfuse_recording: 1`, or the body of a `recording:`
/// section) into `topology`: body data, reference world text, and per segment `imu`, `insole`,
/// `root`, `model`, `filter` replaced and `model_params` / `filter_params` merged key by key
/// (a key given replaces the topology's whole value of that key). A segment name the topology
/// does not have is an error naming the entry.
void apply_description(Topology& topology, const RawValue& description);

/// Reads a description file and merges it (apply_description).
void apply_description_file(Topology& topology, const std::filesystem::path& path);

/// Applies one command-line override (parse_override()). Accepted paths (override_help()):
///   `<segment>.KEY=v` for every key of segment_keys(); for the params keys
///   `<segment>.model_params.k[.k2]=v` or `<segment>.model_params={k: v}` (replaces the map),
///   `*.<...>` (every segment), `switching.policy=v` (drops the old policy's params, with a
///   note), `switching.params.k=v` or `switching.params={k: v}`, `startup.still_seconds=v`,
///   `startup.heading=v`, `joints.<joint>.angles=v`, `driver.name=v`, `driver.params.k=v`,
///   `mode=causal|offline|fixed_lag`, `lag_s=S`.
/// Throws DataError naming the override for an unknown segment or key (listing the known ones).
void apply_override(Topology& topology, const Override& override_value);

/// The structural checks, before any data is read: unique names; every joint with two distinct,
/// known ends; no cycle; all segments joined into one tree; at least one root candidate; every
/// segment with an IMU source, a model and a filter. Throws DataError naming the offending entry
/// and its file:line.
void check_topology(const Topology& topology);

/// Checks that every IMU and insole source the topology names is in `layout` (before reading
/// data). Throws DataError naming the segment, its file:line and the sources the recording has.
/// With `insoles_optional` (a switching policy that finds contacts from the IMUs, or a pass that
/// reads no insole) an insole the recording lacks is no error: that foot has no insole data.
void check_layout(const Topology& topology, const RecordingLayout& layout,
                  std::string_view recording_name, bool insoles_optional = false);

/// A topology for one recording (the topology half of RunInputs, run_assembly.hpp).
struct TopologyRequest {
  std::filesystem::path topology;                    ///< the topology file
  std::optional<std::filesystem::path> recording;    ///< the recording (to find its description)
  std::optional<std::filesystem::path> description;  ///< explicit description file
  std::vector<std::string> overrides;                ///< "a.b.c=value" texts, applied in order
};

/// `<dir>/<stem>_description.yaml` for a recording `<dir>/<stem>.<ext>`, if that file exists.
/// (Defined with the description-precedence rule in core/src/run/run_assembly.cpp.)
std::optional<std::filesystem::path> description_next_to(const std::filesystem::path& recording);

/// Reads the topology, applies the ONE recording description choose_description() picks
/// (explicit file, else `driver_description` — YAML a SensorDriver carries —, else the file
/// beside the recording), applies the overrides and checks the result (check_topology()).
/// Defined in core/src/run/run_assembly.cpp; assemble_run() is the whole run.
Topology assemble_topology(const TopologyRequest& request,
                           std::string_view driver_description = {});

}  // namespace kinfuse::core
