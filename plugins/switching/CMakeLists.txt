# SwitchingPolicy plugins `toe_off`, `max_load`, `fixed`, `imu_stance`: the logic in a static library that
# tests link directly, the registry in the plugin module.
add_library(kinfuse_switching_impl STATIC
  src/load_monitor.cpp src/toe_off_policy.cpp src/max_load_policy.cpp src/fixed_policy.cpp
  src/foot_contact.cpp src/imu_stance_policy.cpp)
target_include_directories(kinfuse_switching_impl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kinfuse_switching_impl PUBLIC kinfuse_sdk)
set_target_properties(kinfuse_switching_impl PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
kinfuse_warnings(kinfuse_switching_impl)

# The module: registry only; its manifest is written post-build by kinfuse-manifest.
kinfuse_add_plugin(kinfuse_switching SOURCES src/registry.cpp LINK_LIBRARIES kinfuse_switching_impl)
