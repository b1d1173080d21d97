// Topology files: parsing into Topology (topology.hpp). Recording descriptions are applied in
// topology_description.cpp, overrides in topology_override.cpp, the structural checks in
// topology_check.cpp.
#include "kinfuse_core/topology.hpp"

#include <cmath>

#include "topology_detail.hpp"

namespace kinfuse::core {

namespace topology_detail {

namespace {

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

}  // namespace

std::string preset_list() {
  std::string list;
  for (const auto& p : kPresets) list += (list.empty() ? "" : ", ") + std::string(p.name);
  return list;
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

}  // namespace topology_detail

using namespace topology_detail;

namespace {

using Kind = RawValue::Kind;

SegmentSpec parse_segment(const RawValue& node, std::size_t index) {
  const std::string what = "segments[" + std::to_string(index) + "]";
  expect_map(node, what);
  check_segment_keys(node, true, what);
  SegmentSpec s;
  s.where = node.where;
  s.name = expect_text(require(node, "name", what), what + ".name");
  if (s.name.empty()) fail(node, what + ": empty segment name");
  const std::string seg = "segment '" + s.name + "'";
  for (const auto& f : segment_fields()) {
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

void parse_startup(const RawValue& node, StartupSpec& startup) {
  expect_map(node, "startup");
  check_keys(node, {"still_seconds", "heading"}, "startup");
  startup.where = node.where;
  if (const RawValue* v = find_child(node, "still_seconds")) {
    startup.still_seconds = parse_still_seconds(*v);
  }
  if (const RawValue* v = find_child(node, "heading")) startup.heading = parse_heading(*v);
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

/// `filter_defaults:`: a map from Filter plugin name to a parameter map.
void parse_filter_defaults(const RawValue& node, Topology& t) {
  if (is_null(node)) return;
  expect_map(node, "filter_defaults");
  for (const auto& [plugin, params] : node.entries) {
    t.filter_defaults.emplace_back(plugin, expect_params(params, "filter_defaults." + plugin));
  }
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

Topology parse_topology(const RawValue& root) {
  expect_map(root, "a topology file");
  check_keys(root,
             {"kinfuse_topology", "name", "description", "plugin_paths", "driver", "mode", "lag_s",
              "startup", "heading_gauge", "switching", "filter_defaults", "segments", "joints",
              "recording"},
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
  if (const RawValue* v = find_child(root, "mode")) {
    t.smoothing.mode = parse_mode(*v);
    t.smoothing_where = v->where;
  }
  if (const RawValue* v = find_child(root, "lag_s")) {
    t.smoothing.lag_s = parse_lag(*v);
    if (t.smoothing.mode != EstimationMode::kFixedLag) {
      t.notes.push_back(v->where + ": lag_s is used only with mode: fixed_lag (mode is " +
                        to_string(t.smoothing.mode) + ")");
    }
    if (t.smoothing_where.empty()) t.smoothing_where = v->where;
  }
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

}  // namespace kinfuse::core
