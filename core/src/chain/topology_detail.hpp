// Internals shared by the topology sources (topology.hpp): reading configuration values with
// errors that name their place, the table of segment keys, and the value parsers that topology
// files and `--set` overrides have in common.
#pragma once

#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kinfuse_core/topology.hpp"

namespace kinfuse::core::topology_detail {

/// " (file:line:column)" of a node, or "" when it has no origin.
std::string at(const RawValue& node);
[[noreturn]] void fail(const RawValue& node, const std::string& message);
bool is_null(const RawValue& node);
const RawValue& expect_map(const RawValue& node, const std::string& what);
std::string expect_text(const RawValue& node, const std::string& what);
double expect_number(const RawValue& node, const std::string& what);
bool expect_bool(const RawValue& node, const std::string& what);
RawParams expect_params(const RawValue& node, const std::string& what);
/// Fails on a key of `map` that is not in `known`, naming the closest (did_you_mean()) and
/// listing the known ones.
void check_keys(const RawValue& map, std::initializer_list<std::string_view> known,
                const std::string& what);
const RawValue& require(const RawValue& map, std::string_view key, const std::string& what);

/// Replaces or appends `key` in `params`.
void put(RawParams& params, const std::string& key, RawValue value);
/// Sets a nested key path (at least one element) inside `params`, creating maps on the way.
void put_path(RawParams& params, const std::vector<std::string>& path, std::size_t from,
              RawValue value);

/// Sets the driver's name; a change of name drops the parameters given for the old driver.
void set_driver(DriverSpec& d, const std::string& name, const std::string& because,
                std::vector<std::string>& notes);
/// A `driver: {name: NAME, params: {...}}` section (topology or recording description); its
/// params are merged key by key into what is there for the same driver.
void parse_driver(const RawValue& node, DriverSpec& d, const std::string& what,
                  std::vector<std::string>& notes);

/// One entry of the table of segment keys: parse, merge (recording description), override, the
/// known-keys errors and the `--set` help text are all driven by it.
struct SegmentField {
  SegmentKey key;
  std::string SegmentSpec::*text = nullptr;
  bool SegmentSpec::*flag = nullptr;
  RawParams SegmentSpec::*params = nullptr;
  std::string SegmentSpec::*where = nullptr;  ///< where the value's origin is kept, if anywhere
};
std::span<const SegmentField> segment_fields();
const SegmentField* find_field(std::string_view key);
/// "imu, insole, ...": the segment keys, for messages.
std::string field_list();
/// An unknown key of a segment entry: the error lists the table's keys (and `name` if allowed).
void check_segment_keys(const RawValue& map, bool with_name, const std::string& what);
/// Sets one field from a configuration value. `merge_params`: params are merged key by key (a
/// recording description); otherwise they replace the whole map (a topology entry, `{...}`).
void set_field(SegmentSpec& s, const SegmentField& f, const RawValue& value,
               const std::string& what, bool merge_params);

/// "hip_right, hip_left, ..., generic": every angle preset, for messages and help.
std::string preset_list();
HeadingPolicy parse_heading(const RawValue& node);
double parse_still_seconds(const RawValue& node);
/// heading_gauge.mode: true for gyro, false for none.
bool parse_gauge_mode(const RawValue& node);
double parse_gauge_interval(const RawValue& node);
/// `mode:` (causal | offline | fixed_lag), with a "did you mean" for a near miss.
EstimationMode parse_mode(const RawValue& node);
/// `lag_s:` the fixed-lag window L, s: finite, > 0 and at most kMaxLagSeconds.
double parse_lag(const RawValue& node);
inline constexpr double kMaxLagSeconds = 60.0;
/// ": did you mean 'X'?" for the name of `known` closest to `name` when it is close (at most a
/// third of its letters differ, at least 2), else "".
std::string did_you_mean(std::string_view name, std::initializer_list<std::string_view> known);

/// "r_foot, r_shank, ...": the topology's segment names, for messages.
std::string segment_list(const Topology& t);
/// " (where)" or "" when `where` is empty.
std::string where_of(const std::string& where);
/// "a.b.c" of an override's key path.
std::string join_path(const std::vector<std::string>& path);

}  // namespace kinfuse::core::topology_detail
