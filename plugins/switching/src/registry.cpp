// The registry of plugin library kinfuse_switching.
#include "kinfuse/plugin.hpp"
#include "kinfuse_switching/policies.hpp"

using kinfuse::switching::FixedPolicy;
using kinfuse::switching::ImuStancePolicy;
using kinfuse::switching::MaxLoadPolicy;
using kinfuse::switching::ToeOffPolicy;

KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(ToeOffPolicy, "toe_off", kSwitchingPolicy, "1.0.0",
                         "The paper's rule: the root moves to the loaded foot at the rear "
                         "leg's toe-off"),
    KINFUSE_PLUGIN_CLASS(MaxLoadPolicy, "max_load", kSwitchingPolicy, "1.0.0",
                         "The more loaded foot is the root, with hysteresis"),
    KINFUSE_PLUGIN_CLASS(FixedPolicy, "fixed", kSwitchingPolicy, "1.0.0", "One fixed root segment"),
    KINFUSE_PLUGIN_CLASS(ImuStancePolicy, "imu_stance", kSwitchingPolicy, "1.0.0",
                         "toe_off on contacts from the insoles where recorded, else from the "
                         "foot IMUs (zero-velocity and rocker phases); free base in flight"))
