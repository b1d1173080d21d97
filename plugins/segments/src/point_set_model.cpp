#include <string>

#include "kinfuse/errors.hpp"
#include "kinfuse_segments/segment_models.hpp"

namespace kinfuse::segments {

PointSetModel::PointSetModel(const Params& params, std::string_view owner)
    : q_si_(params.get_quat("q_si").normalized()), owner_(owner) {
  const Vec3Map& points = params.get_vec3_map("points");
  if (points.empty()) {
    throw ParameterError("points", owner_ +
                                       ": parameter 'points' must name at least one attachment "
                                       "point (IMU -> joint centre, segment frame, m)");
  }
  names_.reserve(points.size());
  points_.reserve(points.size());
  for (const auto& [name, vec] : points) {
    for (const std::string& seen : names_) {
      if (seen == name) {
        throw ParameterError("points", owner_ + ": parameter 'points' names '" + name + "' twice");
      }
    }
    if (name.empty()) {
      throw ParameterError("points", owner_ + ": parameter 'points' has an empty point name");
    }
    names_.push_back(name);
    points_.push_back(vec);
  }
}

std::string_view PointSetModel::point_name(std::size_t i) const {
  if (i >= names_.size()) {
    throw UsageError(owner_ + ": point index " + std::to_string(i) + " out of range (" +
                     std::to_string(names_.size()) + " points)");
  }
  return names_[i];
}

Vec3 PointSetModel::point(std::size_t i) const {
  if (i >= points_.size()) {
    throw UsageError(owner_ + ": point index " + std::to_string(i) + " out of range (" +
                     std::to_string(points_.size()) + " points)");
  }
  return points_[i];
}

std::size_t PointSetModel::require_point(const Params& params, std::string_view key) const {
  const std::string& wanted = params.get_string(key);
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == wanted) return i;
  }
  std::string known;
  for (const std::string& name : names_) known += (known.empty() ? "" : ", ") + name;
  throw ParameterError(std::string(key), owner_ + ": parameter '" + std::string(key) + "' is '" +
                                             wanted + "', which is not among 'points' (" + known +
                                             ")");
}

std::vector<ParamSpec> PointSetModel::common_parameters() {
  return {
      param_quat("q_si", Quat::Identity(),
                 "S_q_I: rotates IMU-frame vectors into the segment frame (eqs 3-5), w x y z"),
      param_required("points", ParamType::kVec3Map, "m",
                     "attachment points (joint centres, pivot): vector from the IMU to each point, "
                     "segment frame"),
  };
}

}  // namespace kinfuse::segments
