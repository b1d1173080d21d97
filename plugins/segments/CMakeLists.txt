# SegmentModel plugins `rigid`, `foot`, `pivot`: the maths in a static library that tests link
# directly, the registry in the plugin module.
add_library(kinfuse_segments_impl STATIC
  src/point_set_model.cpp src/rigid_segment.cpp src/foot_segment.cpp src/pivot_segment.cpp)
target_include_directories(kinfuse_segments_impl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kinfuse_segments_impl PUBLIC kinfuse_sdk)
set_target_properties(kinfuse_segments_impl PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
kinfuse_warnings(kinfuse_segments_impl)

# The module: registry only; its manifest is written post-build by kinfuse-manifest.
kinfuse_add_plugin(kinfuse_segments SOURCES src/registry.cpp LINK_LIBRARIES kinfuse_segments_impl)
