#include "kinfuse_segments/segment_models.hpp"

namespace kinfuse::segments {

PivotSegment::PivotSegment(const Params& params) : PointSetModel(params, "segment model pivot") {
  pivot_to_imu_ = -point(require_point(params, "pivot"));  // pivot -> IMU
}

std::vector<ParamSpec> PivotSegment::parameters() {
  std::vector<ParamSpec> specs = common_parameters();
  specs.push_back(param_required("pivot", ParamType::kString, "",
                                 "the point of 'points' that is fixed in the world (zero "
                                 "acceleration, eq 27)"));
  return specs;
}

Vec3 PivotSegment::contact_lever_arm(const InsoleSample* /*insole*/) const {
  return pivot_to_imu_;  // eq. (27): the pivot is the chain's zero-acceleration start point
}

}  // namespace kinfuse::segments
