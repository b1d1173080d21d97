// Topology files, recording descriptions and overrides: parsing into Topology and the
// structural checks (topology.hpp).
#include "kinfuse_core/topology.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "kinfuse/errors.hpp"

namespace kinfuse::core {
namespace {

using Kind = RawValue::Kind;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct PresetName {
  AnglePreset preset;
  const char* name;
};
constexpr PresetName kPresets[] = {
    {AnglePreset::kHipRight, "hip_right"},     {AnglePreset::kHipLeft, "hip_left"},
    {AnglePreset::kKneeRight, "knee_right"},   {AnglePreset::kKneeLeft, "knee_left"},
    {AnglePreset::kAnkleRight, "ankle_right"}, {AnglePreset::kAnkleLeft, "ankle_left"},
    {AnglePreset::kGeneric, "generic"},
};

/// "hip_right, hip_left, ..., generic": every angle preset, for messages and help.
std::string preset_list() {
  std::string list;
  for (const auto& p : kPresets) list += (list.empty() ? "" : ", ") + std::string(p.name);
  return list;
}

std::string at(const RawValue& node) {
  return node.where.empty() ? std::string() : " (" + node.where + ")";
}

[[noreturn]] void fail(const RawValue& node, const std::string& message) {
  throw DataError(message + at(node));
}

bool is_null(const RawValue& node) {
  return node.kind == Kind::kScalar &&
         (node.scalar.empty() || node.scalar == "~" || node.scalar == "null");
}

const RawValue& expect_map(const RawValue& node, const std::string& what) {
  if (node.kind == Kind::kMap) return node;
  fail(node, what + " must be a map of keys to values");
}

std::string expect_text(const RawValue& node, const std::string& what) {
  if (node.kind != Kind::kScalar) fail(node, what + " must be a single value, not a list or map");
  if (is_null(node)) return {};
  return node.scalar;
}

// Scalars (numbers, booleans) are read by the SDK's parameter parser, the one every plugin
// parameter goes through, so `--set x.root=TRUE` and `filter_params: {flag: TRUE}` agree.
double expect_number(const RawValue& node, const std::string& what) {
  const std::string text = expect_text(node, what);
  double v = kMissing;
  try {
    v = validate(what, {param_double("value", 0.0, "", -kInf, kInf, "")}, {{"value", node}})
            .get_double("value");
  } catch (const ParameterError&) {
    v = kMissing;
  }
  if (!std::isfinite(v)) fail(node, what + " must be a finite number, got '" + text + "'");
  return v;
}

bool expect_bool(const RawValue& node, const std::string& what) {
  const std::string text = expect_text(node, what);
  try {
    return validate(what, {param_bool("value", false, "")}, {{"value", node}}).get_bool("value");
  } catch (const ParameterError&) {
    fail(node, what + " must be true or false, got '" + text + "'");
  }
}

RawParams expect_params(const RawValue& node, const std::string& what) {
  if (is_null(node)) return {};
  return expect_map(node, what).entries;
}

void check_keys(const RawValue& map, std::initializer_list<std::string_view> known,
                const std::string& what) {
  for (const auto& [key, value] : map.entries) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      fail(value, what + ": unknown key '" + key + "' (known: " + list + ")");
    }
  }
}

const RawValue& require(const RawValue& map, std::string_view key, const std::string& what) {
  if (const RawValue* v = find_child(map, key)) return *v;
  fail(map, what + " lacks the required key '" + std::string(key) + "'");
}

/// Replaces or appends `key` in `params`.
void put(RawParams& params, const std::string& key, RawValue value) {
  for (auto& [k, v] : params) {
    if (k == key) {
      v = std::move(value);
      return;
    }
  }
  params.emplace_back(key, std::move(value));
}

/// Sets a nested key path (at least one element) inside `params`, creating maps on the way.
void put_path(RawParams& params, const std::vector<std::string>& path, std::size_t from,
              RawValue value) {
  if (from + 1 == path.size()) {
    put(params, path[from], std::move(value));
    return;
  }
  for (auto& [k, v] : params) {
    if (k == path[from]) {
      if (v.kind != Kind::kMap) {
        v = RawValue{};
        v.kind = Kind::kMap;
        v.where = value.where;
      }
      put_path(v.entries, path, from + 1, std::move(value));
      return;
    }
  }
  RawValue child;
  child.kind = Kind::kMap;
  child.where = value.where;
  put_path(child.entries, path, from + 1, std::move(value));
  params.emplace_back(path[from], std::move(child));
}

/// Sets the driver's name; a change of name drops the parameters given for the old driver.
void set_driver(DriverSpec& d, const std::string& name, const std::string& because,
                std::vector<std::string>& notes) {
  if (!d.name.empty() && name != d.name && !d.params.empty()) {
    notes.push_back(because + " changes the sensor driver from " + d.name + " to " + name +
                    ": the parameters given for " + d.name + " are dropped");
    d.params.clear();
  }
  d.name = name;
}

/// A `driver: {name: NAME, params: {...}}` section (topology or recording description); its
/// params are merged key by key into what is there for the same driver.
void parse_driver(const RawValue& node, DriverSpec& d, const std::string& what,
                  std::vector<std::string>& notes) {
  if (is_null(node)) return;
  expect_map(node, what);
  check_keys(node, {"name", "params"}, what);
  if (const RawValue* v = find_child(node, "name")) {
    set_driver(d, expect_text(*v, what + ".name"), what + " (" + node.where + ")", notes);
    d.where = v->where;
  }
  if (const RawValue* v = find_child(node, "params")) {
    for (auto& [k, val] : expect_params(*v, what + ".params")) put(d.params, k, val);
  }
}

// The one table of segment keys: parse, merge (recording description), override, the
// known-keys errors and the `--set` help text are all driven by it.
struct SegmentField {
  SegmentKey key;
  std::string SegmentSpec::*text = nullptr;
  bool SegmentSpec::*flag = nullptr;
  RawParams SegmentSpec::*params = nullptr;
  std::string SegmentSpec::*where = nullptr;  ///< where the value's origin is kept, if anywhere
};

const SegmentField kSegmentFields[] = {
    {{"imu", SegmentKeyType::kText, "IMU source (columns <imu>_gyr_x_rad_s ...)"},
     &SegmentSpec::imu},
    {{"insole", SegmentKeyType::kText, "insole source (force, COP) of the segment's contact"},
     &SegmentSpec::insole},
    {{"root", SegmentKeyType::kBool, "true: the segment may act as root"},
     nullptr,
     &SegmentSpec::root},
    {{"model", SegmentKeyType::kText, "SegmentModel plugin (rigid, foot, pivot, ...)"},
     &SegmentSpec::model,
     nullptr,
     nullptr,
     &SegmentSpec::model_where},
    {{"model_params", SegmentKeyType::kParams,
      "segment-model parameters (q_si, points.J, ...); nested keys or a {map}"},
     nullptr,
     nullptr,
     &SegmentSpec::model_params},
    {{"filter", SegmentKeyType::kText, "Filter plugin (model_ekf, mekf, ...)"},
     &SegmentSpec::filter,
     nullptr,
     nullptr,
     &SegmentSpec::filter_where},
    {{"filter_params", SegmentKeyType::kParams,
      "filter parameters (kinfuse plugins show NAME); nested keys or a {map}"},
     nullptr,
     nullptr,
     &SegmentSpec::filter_params},
    {{"magnetometer", SegmentKeyType::kText,
      "use (default) | off: withhold the magnetometer after start-up | auto: hand it on while "
      "its field agrees with the trusted segments' (docs/joint_constraints.md)"},
     &SegmentSpec::magnetometer},
};

const SegmentField* find_field(std::string_view key) {
  for (const auto& f : kSegmentFields) {
    if (f.key.name == key) return &f;
  }
  return nullptr;
}

std::string field_list() {
  std::string list;
  for (const auto& f : kSegmentFields) list += (list.empty() ? "" : ", ") + std::string(f.key.name);
  return list;
}

/// An unknown key of a segment entry: the error lists the table's keys (and `name` if allowed).
void check_segment_keys(const RawValue& map, bool with_name, const std::string& what) {
  for (const auto& [key, value] : map.entries) {
    if ((with_name && key == "name") || find_field(key) != nullptr) continue;
    fail(value, what + ": unknown key '" + key + "' (known: " + (with_name ? "name, " : "") +
                    field_list() + ")");
  }
}

/// Sets one field from a configuration value. `merge_params`: params are merged key by key (a
/// recording description); otherwise they replace the whole map (a topology entry, `{...}`).
void set_field(SegmentSpec& s, const SegmentField& f, const RawValue& value,
               const std::string& what, bool merge_params) {
  if (f.where != nullptr) s.*f.where = value.where;
  switch (f.key.type) {
    case SegmentKeyType::kText:
      s.*f.text = expect_text(value, what);
      return;
    case SegmentKeyType::kBool:
      s.*f.flag = expect_bool(value, what);
      return;
    case SegmentKeyType::kParams:
      if (!merge_params) {
        s.*f.params = expect_params(value, what);
        return;
      }
      for (auto& [k, v] : expect_params(value, what)) put(s.*f.params, k, v);
      return;
  }
}

SegmentSpec parse_segment(const RawValue& node, std::size_t index) {
  const std::string what = "segments[" + std::to_string(index) + "]";
  expect_map(node, what);
  check_segment_keys(node, true, what);
  SegmentSpec s;
  s.where = node.where;
  s.name = expect_text(require(node, "name", what), what + ".name");
  if (s.name.empty()) fail(node, what + ": empty segment name");
  const std::string seg = "segment '" + s.name + "'";
  for (const auto& f : kSegmentFields) {
    if (const RawValue* v = find_child(node, f.key.name)) {
      set_field(s, f, *v, seg + "." + std::string(f.key.name), false);
    }
  }
  return s;
}

JointSpec parse_joint(const RawValue& node, std::size_t index) {
  const std::string what = "joints[" + std::to_string(index) + "]";
  expect_map(node, what);
  check_keys(node, {"name", "proximal", "distal", "angles", "constraint", "constraint_params"},
             what);
  JointSpec j;
  j.where = node.where;
  j.name = expect_text(require(node, "name", what), what + ".name");
  if (j.name.empty()) fail(node, what + ": empty joint name");
  const std::string joint = "joint '" + j.name + "'";
  if (const RawValue* v = find_child(node, "proximal")) {
    j.proximal = expect_text(*v, joint + ".proximal");
  }
  if (const RawValue* v = find_child(node, "distal")) j.distal = expect_text(*v, joint + ".distal");
  if (const RawValue* v = find_child(node, "angles")) {
    const std::string text = expect_text(*v, joint + ".angles");
    if (!parse_angle_preset(text, &j.angles)) {
      fail(*v, joint + ".angles: unknown preset '" + text + "' (" + preset_list() + ")");
    }
  }
  if (const RawValue* v = find_child(node, "constraint")) {
    j.constraint = expect_text(*v, joint + ".constraint");
    j.constraint_where = v->where;
  }
  if (const RawValue* v = find_child(node, "constraint_params")) {
    j.constraint_params = expect_params(*v, joint + ".constraint_params");
  }
  return j;
}

HeadingPolicy parse_heading(const RawValue& node) {
  const std::string text = expect_text(node, "startup.heading");
  if (text == "per_segment") return HeadingPolicy::kPerSegment;
  if (text == "common") return HeadingPolicy::kCommon;
  fail(node, "startup.heading must be per_segment or common, got '" + text + "'");
}

double parse_still_seconds(const RawValue& node) {
  const double v = expect_number(node, "startup.still_seconds");
  if (v < 0.0) fail(node, "startup.still_seconds must be >= 0 s");
  return v;
}

void parse_startup(const RawValue& node, StartupSpec& startup) {
  expect_map(node, "startup");
  check_keys(node, {"still_seconds", "heading"}, "startup");
  startup.where = node.where;
  if (const RawValue* v = find_child(node, "still_seconds")) {
    startup.still_seconds = parse_still_seconds(*v);
  }
  if (const RawValue* v = find_child(node, "heading")) startup.heading = parse_heading(*v);
}

bool parse_gauge_mode(const RawValue& node) {
  const std::string text = expect_text(node, "heading_gauge.mode");
  if (text == "none") return false;
  if (text == "gyro") return true;
  fail(node, "heading_gauge.mode must be none or gyro, got '" + text + "'");
}

double parse_gauge_interval(const RawValue& node) {
  const double v = expect_number(node, "heading_gauge.interval");
  if (!(v >= 0.0) || v > 60.0) fail(node, "heading_gauge.interval must be 0..60 s");
  return v;
}

void parse_heading_gauge(const RawValue& node, HeadingGaugeSpec& gauge) {
  expect_map(node, "heading_gauge");
  check_keys(node, {"mode", "interval"}, "heading_gauge");
  gauge.where = node.where;
  if (const RawValue* v = find_child(node, "mode")) gauge.gyro = parse_gauge_mode(*v);
  if (const RawValue* v = find_child(node, "interval")) gauge.interval = parse_gauge_interval(*v);
}

void parse_switching(const RawValue& node, SwitchingSpec& switching) {
  expect_map(node, "switching");
  check_keys(node, {"policy", "params"}, "switching");
  switching.where = node.where;
  if (const RawValue* v = find_child(node, "policy")) {
    switching.policy = expect_text(*v, "switching.policy");
  }
  if (const RawValue* v = find_child(node, "params")) {
    switching.params = expect_params(*v, "switching.params");
  }
}

/// Merges one segment entry of a recording description (or `recording:` section).
void merge_segment(SegmentSpec& s, const RawValue& node) {
  const std::string what = "recording description, segment '" + s.name + "'";
  expect_map(node, what);
  check_segment_keys(node, false, what);
  for (const auto& f : kSegmentFields) {
    if (const RawValue* v = find_child(node, f.key.name)) {
      set_field(s, f, *v, what + "." + std::string(f.key.name), true);
    }
  }
}

std::string segment_list(const Topology& t) {
  std::string list;
  for (const auto& s : t.segments) list += (list.empty() ? "" : ", ") + s.name;
  return list;
}

std::string where_of(const std::string& where) {
  return where.empty() ? "" : " (" + where + ")";
}

std::string join_path(const std::vector<std::string>& path) {
  std::string s;
  for (const auto& p : path) s += (s.empty() ? "" : ".") + p;
  return s;
}

}  // namespace

const char* to_string(HeadingPolicy policy) {
  return policy == HeadingPolicy::kCommon ? "common" : "per_segment";
}

bool parse_angle_preset(std::string_view text, AnglePreset* preset) {
  for (const auto& p : kPresets) {
    if (text == p.name) {
      *preset = p.preset;
      return true;
    }
  }
  return false;
}

const char* to_string(AnglePreset preset) {
  for (const auto& p : kPresets) {
    if (p.preset == preset) return p.name;
  }
  return "generic";
}

ClinicalSigns clinical_signs(AnglePreset preset) {
  // Cardan Z (flexion), X (adduction), Y (rotation) of R_prox^T R_dist with X anterior, Y
  // superior, Z right on both sides: +Z is hip flexion and ankle dorsiflexion, knee extension;
  // +X is adduction on the right, abduction on the left; +Y internal rotation on the right.
  ClinicalSigns s;
  const bool left = preset == AnglePreset::kHipLeft || preset == AnglePreset::kKneeLeft ||
                    preset == AnglePreset::kAnkleLeft;
  const bool knee = preset == AnglePreset::kKneeRight || preset == AnglePreset::kKneeLeft;
  if (preset == AnglePreset::kGeneric) return s;
  s.flexion = knee ? -1.0 : 1.0;
  s.adduction = left ? -1.0 : 1.0;
  s.rotation = left ? -1.0 : 1.0;
  return s;
}

int Topology::find_segment(std::string_view n) const {
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

int Topology::find_joint(std::string_view n) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

double Topology::body_weight_n() const {
  return std::isfinite(body_mass_kg) ? body_mass_kg * kGravity : kMissing;
}

RawParams Topology::filter_params_of(const SegmentSpec& segment) const {
  RawParams out;
  for (const auto& [plugin, params] : filter_defaults) {
    if (plugin == segment.filter) out = params;
  }
  for (const auto& [k, v] : segment.filter_params) put(out, k, v);
  return out;
}

namespace {

/// `filter_defaults:`: a map from Filter plugin name to a parameter map.
void parse_filter_defaults(const RawValue& node, Topology& t) {
  if (is_null(node)) return;
  expect_map(node, "filter_defaults");
  for (const auto& [plugin, params] : node.entries) {
    t.filter_defaults.emplace_back(plugin, expect_params(params, "filter_defaults." + plugin));
  }
}

/// The filter_defaults entry of `plugin`, created empty if there is none.
RawParams& filter_defaults_entry(Topology& t, const std::string& plugin) {
  for (auto& [name, params] : t.filter_defaults) {
    if (name == plugin) return params;
  }
  return t.filter_defaults.emplace_back(plugin, RawParams{}).second;
}

}  // namespace

Topology parse_topology(const RawValue& root) {
  expect_map(root, "a topology file");
  check_keys(root,
             {"kinfuse_topology", "name", "description", "plugin_paths", "driver", "startup",
              "heading_gauge", "switching", "filter_defaults", "segments", "joints", "recording"},
             "topology");
  const RawValue& version = require(root, "kinfuse_topology", "a topology file");
  if (expect_text(version, "kinfuse_topology") != "1") {
    fail(version, "kinfuse_topology: unsupported version '" + version.scalar + "' (expected 1)");
  }
  Topology t;
  t.where = root.where;
  if (const RawValue* v = find_child(root, "name")) t.name = expect_text(*v, "name");
  if (const RawValue* v = find_child(root, "description")) {
    t.description = expect_text(*v, "description");
  }
  if (const RawValue* v = find_child(root, "plugin_paths")) {
    if (!is_null(*v)) {
      if (v->kind != Kind::kList) fail(*v, "plugin_paths must be a list of directories");
      for (const RawValue& item : v->items)
        t.plugin_paths.emplace_back(expect_text(item, "plugin_paths[]"));
    }
  }
  if (const RawValue* v = find_child(root, "driver")) parse_driver(*v, t.driver, "driver", t.notes);
  if (const RawValue* v = find_child(root, "startup")) parse_startup(*v, t.startup);
  if (const RawValue* v = find_child(root, "heading_gauge")) {
    parse_heading_gauge(*v, t.heading_gauge);
  }
  if (const RawValue* v = find_child(root, "switching")) parse_switching(*v, t.switching);
  if (const RawValue* v = find_child(root, "filter_defaults")) parse_filter_defaults(*v, t);
  const RawValue& segments = require(root, "segments", "a topology file");
  if (segments.kind != Kind::kList) fail(segments, "segments must be a list of segment entries");
  for (std::size_t i = 0; i < segments.items.size(); ++i) {
    t.segments.push_back(parse_segment(segments.items[i], i));
  }
  if (const RawValue* v = find_child(root, "joints")) {
    if (!is_null(*v)) {
      if (v->kind != Kind::kList) fail(*v, "joints must be a list of joint entries");
      for (std::size_t i = 0; i < v->items.size(); ++i) {
        t.joints.push_back(parse_joint(v->items[i], i));
      }
    }
  }
  if (const RawValue* v = find_child(root, "recording")) apply_description(t, *v);
  return t;
}

Topology read_topology(const std::filesystem::path& path) {
  const RawValue root = load_config_file(path);
  Topology t = parse_topology(root);
  if (t.where.empty()) t.where = path.string();
  const RawValue* listed = find_child(root, "plugin_paths");
  for (std::size_t i = 0; i < t.plugin_paths.size(); ++i) {
    auto& p = t.plugin_paths[i];
    if (p.is_relative()) p = path.parent_path() / p;
    std::error_code ec;
    if (!std::filesystem::is_directory(p, ec)) {
      const std::string where =
          listed != nullptr && i < listed->items.size() ? listed->items[i].where : t.where;
      t.notes.push_back(
          where + ": plugin_paths directory '" + p.string() +
          (std::filesystem::exists(p, ec) ? "' is not a directory" : "' does not exist") +
          " (no plugins are searched there)");
    }
  }
  return t;
}

Topology load_topology(const std::filesystem::path& path) {
  Topology t = read_topology(path);
  check_topology(t);
  return t;
}

void apply_description(Topology& t, const RawValue& d) {
  expect_map(d, "a recording description");
  check_keys(d, {"kinfuse_recording", "body", "reference_world", "driver", "segments"},
             "recording description");
  if (const RawValue* v = find_child(d, "driver")) {
    parse_driver(*v, t.driver, "recording description driver", t.notes);
  }
  if (const RawValue* v = find_child(d, "kinfuse_recording")) {
    if (expect_text(*v, "kinfuse_recording") != "1") {
      fail(*v, "kinfuse_recording: unsupported version '" + v->scalar + "' (expected 1)");
    }
  }
  if (const RawValue* body = find_child(d, "body")) {
    expect_map(*body, "body");
    check_keys(*body, {"height_m", "mass_kg"}, "body");
    if (const RawValue* v = find_child(*body, "height_m")) {
      t.body_height_m = expect_number(*v, "body.height_m");
      if (!(t.body_height_m >= 0.3 && t.body_height_m <= 3.0))  // #13: a human body
        fail(*v, "body.height_m must be in 0.3..3 m, got '" + v->scalar + "'");
    }
    if (const RawValue* v = find_child(*body, "mass_kg")) {
      t.body_mass_kg = expect_number(*v, "body.mass_kg");
      if (!(t.body_mass_kg >= 2.0 && t.body_mass_kg <= 500.0))  // #13: a human body
        fail(*v, "body.mass_kg must be in 2..500 kg, got '" + v->scalar + "'");
    }
  }
  if (const RawValue* v = find_child(d, "reference_world")) {
    t.reference_world = expect_text(*v, "reference_world");
  }
  if (const RawValue* segs = find_child(d, "segments")) {
    if (is_null(*segs)) return;
    expect_map(*segs, "recording description segments");
    for (const auto& [name, entry] : segs->entries) {
      const int s = t.find_segment(name);
      if (s < 0) {
        fail(entry, "recording description names segment '" + name +
                        "', which the topology does not have (segments: " + segment_list(t) + ")");
      }
      merge_segment(t.segments[static_cast<std::size_t>(s)], entry);
    }
  }
}

void apply_description_file(Topology& t, const std::filesystem::path& path) {
  apply_description(t, load_config_file(path));
}

namespace {

/// `<prefix>.params=` (or `<segment>.filter_params=`): a `{map}` replaces the whole map, a
/// nested key (`...params.K[.K2]=v`) sets one entry.
void override_params(RawParams& params, const Override& o, std::size_t from,
                     const std::string& text) {
  if (o.path.size() > from) {
    put_path(params, o.path, from, o.value);
    return;
  }
  if (o.value.kind == Kind::kMap) {
    params = o.value.entries;
    return;
  }
  fail(o.value, "override '" + text + "' needs a parameter name (" + text +
                    ".KEY=VALUE) or a map (" + text + "={KEY: VALUE, ...})");
}

void apply_segment_override(SegmentSpec& s, const Override& o, const std::string& text) {
  const auto& path = o.path;
  const std::string& key = path[1];
  const SegmentField* f = find_field(key);
  if (f == nullptr) {
    fail(o.value, "override '" + text + "': unknown segment key '" + key +
                      "' (known: " + field_list() + ")");
  }
  if (f->key.type == SegmentKeyType::kParams) {
    override_params(s.*f->params, o, 2, text);
    return;
  }
  if (path.size() != 2) fail(o.value, "override '" + text + "': '" + key + "' has no sub-keys");
  set_field(s, *f, o.value, text, false);
}

void set_policy(Topology& t, const std::string& policy, const std::string& because) {
  if (policy != t.switching.policy && !t.switching.params.empty()) {
    std::string keys;
    for (const auto& [k, v] : t.switching.params) keys += (keys.empty() ? "" : ", ") + k;
    t.notes.push_back(because + " changes the switching policy from " + t.switching.policy +
                      " to " + policy + ": the parameters of " + t.switching.policy + " (" + keys +
                      ") are dropped; give the new policy's with switching.params.KEY=VALUE");
    t.switching.params.clear();
  }
  t.switching.policy = policy;
}

}  // namespace

const std::vector<SegmentKey>& segment_keys() {
  static const std::vector<SegmentKey> keys = [] {
    std::vector<SegmentKey> out;
    for (const auto& f : kSegmentFields) out.push_back(f.key);
    return out;
  }();
  return keys;
}

std::string override_help() {
  std::string out;
  auto line = [&](const std::string& key, std::string_view what) {
    std::string l = "  " + key;
    if (l.size() < 40) l.resize(40, ' ');
    out += l + " " + std::string(what) + "\n";
  };
  for (const auto& f : kSegmentFields) {
    const std::string name(f.key.name);
    line(f.key.type == SegmentKeyType::kParams ? "<segment>." + name + ".KEY=VALUE"
                                               : "<segment>." + name + "=VALUE",
         f.key.help);
  }
  line("*.KEY...=VALUE", "the same for every segment");
  line("switching.policy=NAME", "the switching policy (its old parameters are dropped)");
  line("switching.params.KEY=VALUE", "a policy parameter (or switching.params={KEY: VALUE})");
  line("filter_defaults.<filter>.KEY=VALUE", "a parameter of every segment using that filter");
  line("startup.still_seconds=S", "initial still period, s");
  line("startup.heading=per_segment|common", "start-up heading policy");
  line("heading_gauge.mode=none|gyro", "fix the common heading to gyro integration");
  line("heading_gauge.interval=S", "how often the gauge turns the chain back, s");
  line("joints.<joint>.angles=PRESET", preset_list());
  line("joints.<joint|*>.constraint=none|hinge|spherical", "joint constraint");
  line("joints.<joint|*>.constraint_params.KEY=V", "its parameters (docs/joint_constraints.md)");
  line("driver.name=NAME, driver.params.KEY=V", "the sensor driver (as --driver, --driver-param)");
  return out;
}

void apply_override(Topology& t, const Override& o) {
  const std::string text = join_path(o.path);
  if (o.path.size() < 2) {
    fail(o.value, "override '" + text +
                      "' must be <segment>.<key>=value, switching.*, startup.*, heading_gauge.*, "
                      "joints.*, driver.*, filter_defaults.*");
  }
  const std::string& head = o.path[0];
  if (head == "switching") {
    if (o.path[1] == "policy" && o.path.size() == 2) {
      set_policy(t, expect_text(o.value, text), "override '" + text + "'");
    } else if (o.path[1] == "params") {
      override_params(t.switching.params, o, 2, text);
    } else {
      fail(o.value, "override '" + text +
                        "': use switching.policy=NAME, switching.params.KEY=VALUE or "
                        "switching.params={KEY: VALUE}");
    }
    return;
  }
  if (head == "driver") {
    if (o.path[1] == "name" && o.path.size() == 2) {
      set_driver(t.driver, expect_text(o.value, text), "override '" + text + "'", t.notes);
    } else if (o.path[1] == "params") {
      override_params(t.driver.params, o, 2, text);
    } else {
      fail(o.value, "override '" + text + "': use driver.name=NAME or driver.params.KEY=VALUE");
    }
    return;
  }
  if (head == "filter_defaults") {
    override_params(filter_defaults_entry(t, o.path[1]), o, 2, text);
    return;
  }
  if (head == "startup") {
    if (o.path.size() == 2 && o.path[1] == "still_seconds") {
      t.startup.still_seconds = parse_still_seconds(o.value);
    } else if (o.path.size() == 2 && o.path[1] == "heading") {
      t.startup.heading = parse_heading(o.value);
    } else {
      fail(o.value, "override '" + text + "': use startup.still_seconds or startup.heading");
    }
    return;
  }
  if (head == "heading_gauge") {
    if (o.path.size() == 2 && o.path[1] == "mode") {
      t.heading_gauge.gyro = parse_gauge_mode(o.value);
    } else if (o.path.size() == 2 && o.path[1] == "interval") {
      t.heading_gauge.interval = parse_gauge_interval(o.value);
    } else {
      fail(o.value, "override '" + text + "': use heading_gauge.mode or heading_gauge.interval");
    }
    t.heading_gauge.where = "--set " + text;
    return;
  }
  if (head == "joints" && o.path.size() >= 3 &&
      (o.path[2] == "constraint" || o.path[2] == "constraint_params")) {
    const int j = t.find_joint(o.path[1]);
    if (j < 0 && o.path[1] != "*") {
      std::string joints;
      for (const auto& jt : t.joints) joints += (joints.empty() ? "" : ", ") + jt.name;
      fail(o.value, "override '" + text + "': unknown joint '" + o.path[1] +
                        "' (joints: " + (joints.empty() ? "none" : joints) + "; or *)");
    }
    for (std::size_t k = 0; k < t.joints.size(); ++k) {
      if (j >= 0 && static_cast<std::size_t>(j) != k) continue;
      JointSpec& js = t.joints[k];
      if (o.path[2] == "constraint") {
        if (o.path.size() != 3)
          fail(o.value, "override '" + text + "': 'constraint' has no sub-keys");
        js.constraint = expect_text(o.value, text);
        js.constraint_where = "--set " + text;
      } else {
        override_params(js.constraint_params, o, 3, text);
      }
    }
    return;
  }
  if (head == "joints") {
    const int j = o.path.size() == 3 && o.path[2] == "angles" ? t.find_joint(o.path[1]) : -1;
    if (j < 0) {
      std::string joints;
      for (const auto& jt : t.joints) joints += (joints.empty() ? "" : ", ") + jt.name;
      fail(o.value, "override '" + text + "': use joints.<joint>.angles=PRESET (joints: " +
                        (joints.empty() ? "none" : joints) + "; presets: " + preset_list() + ")");
    }
    const std::string v = expect_text(o.value, text);
    if (!parse_angle_preset(v, &t.joints[static_cast<std::size_t>(j)].angles)) {
      fail(o.value, "override '" + text + "': unknown angle preset '" + v +
                        "' (presets: " + preset_list() + ")");
    }
    return;
  }
  if (head == "*") {
    for (auto& s : t.segments) apply_segment_override(s, o, text);
    return;
  }
  const int s = t.find_segment(head);
  if (s < 0) {
    fail(o.value, "override '" + text + "': unknown segment '" + head +
                      "' (segments: " + segment_list(t) +
                      "; or *, switching, startup, joints, driver, filter_defaults)");
  }
  apply_segment_override(t.segments[static_cast<std::size_t>(s)], o, text);
}

void check_topology(const Topology& t) {
  const std::string file = where_of(t.where);
  if (t.segments.empty()) throw DataError("topology has no segments" + file);
  // Segments: unique names, IMU source, model, filter.
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    const SegmentSpec& s = t.segments[i];
    const std::string seg = "segment '" + s.name + "'" + where_of(s.where);
    for (std::size_t k = 0; k < i; ++k) {
      if (t.segments[k].name == s.name) {
        throw DataError(seg + ": segment name given twice (first at " + t.segments[k].where + ")");
      }
    }
    if (s.imu.empty()) {
      throw DataError(seg +
                      " has no IMU source: give `imu:` in the topology, the recording "
                      "description or --set " +
                      s.name + ".imu=SOURCE");
    }
    if (s.model.empty()) throw DataError(seg + " has no `model:` (rigid, foot, pivot, ...)");
    if (s.filter.empty()) throw DataError(seg + " has no `filter:` (model_ekf, ...)");
    if (!s.magnetometer.empty() && s.magnetometer != "use" && s.magnetometer != "off" &&
        s.magnetometer != "auto") {
      throw DataError(seg + ": magnetometer must be use, off or auto, got '" + s.magnetometer +
                      "'");
    }
  }
  // Joints: unique names, two distinct known ends, no cycle (union-find over the segments).
  std::vector<std::size_t> parent(t.segments.size());
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t i = 0; i < t.joints.size(); ++i) {
    const JointSpec& j = t.joints[i];
    const std::string joint = "joint '" + j.name + "'" + where_of(j.where);
    for (std::size_t k = 0; k < i; ++k) {
      if (t.joints[k].name == j.name) {
        throw DataError(joint + ": joint name given twice (first at " + t.joints[k].where + ")");
      }
    }
    if (j.proximal.empty() || j.distal.empty()) {
      throw DataError(joint + " needs two ends: give both `proximal:` and `distal:`");
    }
    const int a = t.find_segment(j.proximal);
    const int b = t.find_segment(j.distal);
    if (a < 0 || b < 0) {
      throw DataError(joint + " names unknown segment '" + (a < 0 ? j.proximal : j.distal) +
                      "' (segments: " + segment_list(t) + ")");
    }
    if (a == b) throw DataError(joint + " joins segment '" + j.proximal + "' to itself");
    if (j.constraint != "none" && j.constraint != "hinge" && j.constraint != "spherical") {
      throw DataError(joint + ": constraint must be none, hinge or spherical, got '" +
                      j.constraint + "'" + where_of(j.constraint_where));
    }
    const std::size_t ra = find(static_cast<std::size_t>(a));
    const std::size_t rb = find(static_cast<std::size_t>(b));
    if (ra == rb) {
      throw DataError(joint + " closes a cycle: '" + j.proximal + "' and '" + j.distal +
                      "' are already connected by other joints (a chain must be a tree)");
    }
    parent[ra] = rb;
  }
  // One tree: every segment connected to the first one.
  for (std::size_t i = 1; i < t.segments.size(); ++i) {
    if (find(i) != find(0)) {
      throw DataError("segment '" + t.segments[i].name + "'" + where_of(t.segments[i].where) +
                      " is not joined to the chain of segment '" + t.segments[0].name +
                      "': add a joint (a chain is one tree of segments)");
    }
  }
  const bool any_root = std::any_of(t.segments.begin(), t.segments.end(),
                                    [](const SegmentSpec& s) { return s.root; });
  if (!any_root) {
    throw DataError("topology has no root candidate: mark at least one segment `root: true`" +
                    file);
  }
}

void check_layout(const Topology& t, const RecordingLayout& layout,
                  std::string_view recording_name) {
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s.empty() ? std::string("none") : s;
  };
  for (const SegmentSpec& s : t.segments) {
    const auto& imus = layout.imu_sources;
    if (std::find(imus.begin(), imus.end(), s.imu) == imus.end()) {
      throw DataError("segment '" + s.name + "'" + where_of(s.where) + ": IMU source '" + s.imu +
                      "' is not in " + std::string(recording_name) +
                      " (IMU sources there: " + list(imus) + ")");
    }
    if (!s.insole.empty()) {
      const auto& ins = layout.insole_sources;
      if (std::find(ins.begin(), ins.end(), s.insole) == ins.end()) {
        throw DataError("segment '" + s.name + "'" + where_of(s.where) + ": insole source '" +
                        s.insole + "' is not in " + std::string(recording_name) +
                        " (insole sources there: " + list(ins) + ")");
      }
    }
  }
}

}  // namespace kinfuse::core
