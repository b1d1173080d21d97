// A test plugin library with one switching policy, named by the compile definition KFT_NAME.
// Built several times: against another SDK version, for another ABI, and twice under one name.
#include "fixed_root.hpp"
#include "kinfuse/plugin.hpp"

#ifndef KFT_NAME
#error "KFT_NAME must name the plugin"
#endif

KINFUSE_PLUGIN_LIBRARY(KINFUSE_PLUGIN_CLASS(kft::FixedRoot, KFT_NAME, kSwitchingPolicy, "1.0.0",
                                            "test: single fixed-root policy"));
