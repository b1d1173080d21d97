# The SDK: the public headers a plugin author builds against, and the small shared library that
# holds their out-of-line parts (error types, parameter validation, interface key functions).
configure_file(include/kinfuse/version.hpp.in
               ${PROJECT_BINARY_DIR}/sdk/include/kinfuse/version.hpp @ONLY)

add_library(kinfuse_sdk SHARED src/errors.cpp src/interfaces.cpp src/names.cpp src/params.cpp
  src/smoothing.cpp)
add_library(kinfuse::sdk ALIAS kinfuse_sdk)
target_include_directories(kinfuse_sdk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/sdk/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(kinfuse_sdk PUBLIC Eigen3::Eigen)
target_compile_features(kinfuse_sdk PUBLIC cxx_std_20)
set_target_properties(kinfuse_sdk PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME sdk)
kinfuse_warnings(kinfuse_sdk)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/conformance/CMakeLists.txt)
  add_subdirectory(conformance)
endif()
