# Filter plugins `model_ekf`, `gravity_ekf`, `mekf`, `gyro_integration`, `complementary`: the
# maths in a static library that tests and benchmarks link directly, the registry in the module.
add_library(kinfuse_filters_impl STATIC
  src/input_validity.cpp src/startup.cpp src/quat_rate_ekf.cpp src/mekf.cpp
  src/gyro_integration.cpp src/complementary.cpp src/measurement_gates.cpp src/vqf.cpp
  src/quat_rate_ekf_correction.cpp src/mekf_correction.cpp src/quat_rate_ekf_smoothing.cpp
  src/mekf_smoothing.cpp)
target_include_directories(kinfuse_filters_impl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kinfuse_filters_impl PUBLIC kinfuse_sdk)
set_target_properties(kinfuse_filters_impl PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
kinfuse_warnings(kinfuse_filters_impl)

# The module: registry only; its manifest is written post-build by kinfuse-manifest.
kinfuse_add_plugin(kinfuse_filters SOURCES src/registry.cpp LINK_LIBRARIES kinfuse_filters_impl)
