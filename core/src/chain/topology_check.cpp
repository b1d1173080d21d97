// The structural checks of a Topology, alone and against a recording's layout (topology.hpp).
#include <algorithm>
#include <numeric>

#include "kinfuse/errors.hpp"
#include "topology_detail.hpp"

namespace kinfuse::core {

using topology_detail::segment_list;
using topology_detail::where_of;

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

void check_layout(const Topology& t, const RecordingLayout& layout, std::string_view recording_name,
                  bool insoles_optional) {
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
    if (!s.insole.empty() && !insoles_optional) {
      const auto& ins = layout.insole_sources;
      if (std::find(ins.begin(), ins.end(), s.insole) == ins.end()) {
        throw DataError("segment '" + s.name + "'" + where_of(s.where) + ": insole source '" +
                        s.insole + "' is not in " + std::string(recording_name) +
                        " (insole sources there: " + list(ins) +
                        "); for a recording without this insole give the segment `insole: \"\"` "
                        "in the recording description, or use switching policy imu_stance "
                        "(contacts from the foot IMUs; docs/chains.md, \"Without insoles\")");
      }
    }
  }
}

}  // namespace kinfuse::core
