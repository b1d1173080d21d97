#include <cmath>

#include "kinfuse/errors.hpp"
#include "kinfuse_segments/segment_models.hpp"

namespace kinfuse::segments {
namespace {

constexpr const char* kOwner = "segment model foot";

}  // namespace

FootSegment::FootSegment(const Params& params)
    : PointSetModel(params, kOwner),
      imu_height_(params.get_double("imu_height")),
      default_cop_(params.get_vec3("default_cop")) {
  std::size_t origin = 0;
  if (params.get_string("origin").empty()) {
    if (point_count() != 1) {
      throw ParameterError("origin", std::string(kOwner) +
                                         ": parameter 'origin' must name the point at the foot "
                                         "frame's origin (the ankle joint centre) when 'points' "
                                         "has more than one entry");
    }
  } else {
    origin = require_point(params, "origin");
  }
  imu_position_ = -point(origin);  // IMU in the ankle-centred foot frame
}

std::vector<ParamSpec> FootSegment::parameters() {
  std::vector<ParamSpec> specs = common_parameters();
  specs.push_back(param_string("origin", "", {},
                               "the point at the foot frame's origin (ankle joint centre); the "
                               "insole COP is given relative to it; empty = the only point"));
  ParamSpec height = param_required("imu_height", ParamType::kDouble, "m",
                                    "height h of the IMU above the sole (eq 28)");
  height.min = 0.0;
  height.max = 1.0;
  specs.push_back(height);
  specs.push_back(param_vec3("default_cop", Vec3::Zero(), "m",
                             "centre of pressure used when the insole sample is missing, foot "
                             "frame (only X and Z are used)"));
  return specs;
}

Vec3 FootSegment::contact_lever_arm(const InsoleSample* insole) const {
  const bool measured =
      insole != nullptr && std::isfinite(insole->cop.x()) && std::isfinite(insole->cop.z());
  const double cop_x = measured ? insole->cop.x() : default_cop_.x();
  const double cop_z = measured ? insole->cop.z() : default_cop_.z();
  // eq. (28): from the COP on the sole (plane Y = p_I.y - h) to the IMU.
  return Vec3(imu_position_.x() - cop_x, imu_height_, imu_position_.z() - cop_z);
}

}  // namespace kinfuse::segments
