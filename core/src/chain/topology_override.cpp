// `--set` overrides of a Topology and their help text (topology.hpp).
#include "kinfuse/errors.hpp"
#include "topology_detail.hpp"

namespace kinfuse::core {

using namespace topology_detail;

namespace {

using Kind = RawValue::Kind;

/// The filter_defaults entry of `plugin`, created empty if there is none.
RawParams& filter_defaults_entry(Topology& t, const std::string& plugin) {
  for (auto& [name, params] : t.filter_defaults) {
    if (name == plugin) return params;
  }
  return t.filter_defaults.emplace_back(plugin, RawParams{}).second;
}

/// `<prefix>.params=` (or `<segment>.filter_params=`): a `{map}` replaces the
/// whole map, a nested key (`...params.K[.K2]=v`) sets one entry.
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
    for (const auto& f : segment_fields()) out.push_back(f.key);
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
  for (const auto& f : segment_fields()) {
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
  line("mode=causal|offline|fixed_lag", "estimation: causal (live), whole recording, fixed lag");
  line("lag_s=S", "the fixed-lag window L, s (mode=fixed_lag)");
  line("joints.<joint>.angles=PRESET", preset_list());
  line("joints.<joint|*>.constraint=none|hinge|spherical", "joint constraint");
  line("joints.<joint|*>.constraint_params.KEY=V", "its parameters (docs/joint_constraints.md)");
  line("driver.name=NAME, driver.params.KEY=V", "the sensor driver (as --driver, --driver-param)");
  return out;
}

namespace {

void override_switching(Topology& t, const Override& o, const std::string& text) {
  if (o.path[1] == "policy" && o.path.size() == 2) {
    set_policy(t, expect_text(o.value, text), "override '" + text + "'");
  } else if (o.path[1] == "params") {
    override_params(t.switching.params, o, 2, text);
  } else {
    fail(o.value, "override '" + text +
                      "': use switching.policy=NAME, switching.params.KEY=VALUE or "
                      "switching.params={KEY: VALUE}");
  }
}

void override_driver(Topology& t, const Override& o, const std::string& text) {
  if (o.path[1] == "name" && o.path.size() == 2) {
    set_driver(t.driver, expect_text(o.value, text), "override '" + text + "'", t.notes);
  } else if (o.path[1] == "params") {
    override_params(t.driver.params, o, 2, text);
  } else {
    fail(o.value, "override '" + text + "': use driver.name=NAME or driver.params.KEY=VALUE");
  }
}

void override_startup(Topology& t, const Override& o, const std::string& text) {
  if (o.path.size() == 2 && o.path[1] == "still_seconds") {
    t.startup.still_seconds = parse_still_seconds(o.value);
  } else if (o.path.size() == 2 && o.path[1] == "heading") {
    t.startup.heading = parse_heading(o.value);
  } else {
    fail(o.value, "override '" + text + "': use startup.still_seconds or startup.heading");
  }
}

void override_heading_gauge(Topology& t, const Override& o, const std::string& text) {
  if (o.path.size() == 2 && o.path[1] == "mode") {
    t.heading_gauge.gyro = parse_gauge_mode(o.value);
  } else if (o.path.size() == 2 && o.path[1] == "interval") {
    t.heading_gauge.interval = parse_gauge_interval(o.value);
  } else {
    fail(o.value, "override '" + text + "': use heading_gauge.mode or heading_gauge.interval");
  }
  t.heading_gauge.where = "--set " + text;
}

std::string joint_list(const Topology& t) {
  std::string joints;
  for (const auto& jt : t.joints) joints += (joints.empty() ? "" : ", ") + jt.name;
  return joints.empty() ? "none" : joints;
}

/// joints.<joint|*>.constraint=... and joints.<joint|*>.constraint_params...
void override_joint_constraint(Topology& t, const Override& o, const std::string& text) {
  const int j = t.find_joint(o.path[1]);
  if (j < 0 && o.path[1] != "*") {
    fail(o.value, "override '" + text + "': unknown joint '" + o.path[1] +
                      "' (joints: " + joint_list(t) + "; or *)");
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
}

/// joints.<joint>.angles=PRESET
void override_joint_angles(Topology& t, const Override& o, const std::string& text) {
  const int j = o.path.size() == 3 && o.path[2] == "angles" ? t.find_joint(o.path[1]) : -1;
  if (j < 0) {
    fail(o.value, "override '" + text + "': use joints.<joint>.angles=PRESET (joints: " +
                      joint_list(t) + "; presets: " + preset_list() + ")");
  }
  const std::string v = expect_text(o.value, text);
  if (!parse_angle_preset(v, &t.joints[static_cast<std::size_t>(j)].angles)) {
    fail(o.value, "override '" + text + "': unknown angle preset '" + v +
                      "' (presets: " + preset_list() + ")");
  }
}

}  // namespace

void apply_override(Topology& t, const Override& o) {
  const std::string text = join_path(o.path);
  if (o.path.size() == 1 && o.path[0] == "mode") {
    t.smoothing.mode = parse_mode(o.value);
    t.smoothing_where = o.value.where;
    return;
  }
  if (o.path.size() == 1 && o.path[0] == "lag_s") {
    t.smoothing.lag_s = parse_lag(o.value);
    t.smoothing_where = o.value.where;
    return;
  }
  if (o.path.size() < 2) {
    fail(o.value,
         "override '" + text + "' must be <segment>.<key>=value, mode=, lag_s=, " +
             "switching.*, startup.*, heading_gauge.*, joints.*, driver.*, " + "filter_defaults.*" +
             did_you_mean(o.path[0], {"mode", "lag_s", "switching", "startup", "heading_gauge",
                                      "joints", "driver", "filter_defaults"}));
  }
  const std::string& head = o.path[0];
  if (head == "switching") return override_switching(t, o, text);
  if (head == "driver") return override_driver(t, o, text);
  if (head == "filter_defaults")
    return override_params(filter_defaults_entry(t, o.path[1]), o, 2, text);
  if (head == "startup") return override_startup(t, o, text);
  if (head == "heading_gauge") return override_heading_gauge(t, o, text);
  if (head == "joints" && o.path.size() >= 3 &&
      (o.path[2] == "constraint" || o.path[2] == "constraint_params"))
    return override_joint_constraint(t, o, text);
  if (head == "joints") return override_joint_angles(t, o, text);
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

}  // namespace kinfuse::core
