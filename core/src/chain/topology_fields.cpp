// Reading configuration values and the table of segment keys (topology_detail.hpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "kinfuse/errors.hpp"
#include "kinfuse/names.hpp"
#include "topology_detail.hpp"

namespace kinfuse::core::topology_detail {

namespace {

using Kind = RawValue::Kind;
constexpr double kInf = std::numeric_limits<double>::infinity();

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

}  // namespace

std::string at(const RawValue& node) {
  return node.where.empty() ? std::string() : " (" + node.where + ")";
}

void fail(const RawValue& node, const std::string& message) {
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

std::string did_you_mean(std::string_view name, std::initializer_list<std::string_view> known) {
  std::string_view best;
  std::size_t best_distance = std::string::npos;
  for (std::string_view k : known) {
    const std::size_t d = edit_distance(name, k);
    if (d < best_distance) {
      best_distance = d;
      best = k;
    }
  }
  if (best.empty() || best_distance > std::max<std::size_t>(2, name.size() / 3)) return {};
  return ": did you mean '" + std::string(best) + "'?";
}

void check_keys(const RawValue& map, std::initializer_list<std::string_view> known,
                const std::string& what) {
  for (const auto& [key, value] : map.entries) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      fail(value, what + ": unknown key '" + key + "'" + did_you_mean(key, known) +
                      " (known: " + list + ")");
    }
  }
}

EstimationMode parse_mode(const RawValue& node) {
  const std::string text = expect_text(node, "mode");
  EstimationMode mode = EstimationMode::kCausal;
  if (parse_estimation_mode(text, &mode)) return mode;
  fail(node, "mode must be causal, offline or fixed_lag, got '" + text + "'" +
                 did_you_mean(text, {"causal", "offline", "fixed_lag"}));
}

double parse_lag(const RawValue& node) {
  const double v = expect_number(node, "lag_s");
  if (!(v > 0.0) || v > kMaxLagSeconds) {
    fail(node, "lag_s (the fixed-lag window) must be > 0 and at most " +
                   std::to_string(static_cast<int>(kMaxLagSeconds)) + " s, got '" +
                   expect_text(node, "lag_s") + "'");
  }
  return v;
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

std::span<const SegmentField> segment_fields() {
  return kSegmentFields;
}

const SegmentField* find_field(std::string_view key) {
  for (const auto& f : segment_fields()) {
    if (f.key.name == key) return &f;
  }
  return nullptr;
}

std::string field_list() {
  std::string list;
  for (const auto& f : segment_fields())
    list += (list.empty() ? "" : ", ") + std::string(f.key.name);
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

}  // namespace kinfuse::core::topology_detail
