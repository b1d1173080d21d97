#include "kinfuse/errors.hpp"
#include "kinfuse_segments/segment_models.hpp"

namespace kinfuse::segments {

RigidSegment::RigidSegment(const Params& params) : PointSetModel(params, "segment model rigid") {}

std::vector<ParamSpec> RigidSegment::parameters() {
  return common_parameters();
}

Vec3 RigidSegment::contact_lever_arm(const InsoleSample* /*insole*/) const {
  throw UsageError(
      "segment model rigid: contact_lever_arm() called on a segment without ground contact "
      "(has_contact() is false; it cannot be the root)");
}

}  // namespace kinfuse::segments
