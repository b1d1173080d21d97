// The registry of plugin library kinfuse_segments.
#include "kinfuse/plugin.hpp"
#include "kinfuse_segments/segment_models.hpp"

using kinfuse::segments::FootSegment;
using kinfuse::segments::PivotSegment;
using kinfuse::segments::RigidSegment;

KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(RigidSegment, "rigid", kSegmentModel, "1.0.0",
                         "Rigid segment with named joint centres, no ground contact"),
    KINFUSE_PLUGIN_CLASS(FootSegment, "foot", kSegmentModel, "1.0.0",
                         "Foot: rigid segment with ground contact at the insole COP (eq 28)"),
    KINFUSE_PLUGIN_CLASS(PivotSegment, "pivot", kSegmentModel, "1.0.0",
                         "Segment hinged to a point fixed in the world (pendulum)"))
