# The conformance suite: GoogleTest property checks per plugin kind, against the SDK only.
# kinfuse_conformance is a shared library (kinfuse::conformance); the counting operator new that
# its allocation checks need is compiled into the test runner through the interface target
# kinfuse_conformance_allocation_hooks (kinfuse::conformance_allocation_hooks).
find_package(GTest REQUIRED)

add_library(kinfuse_conformance SHARED
  src/runner.cpp src/common.cpp src/filter_checks.cpp src/driver_checks.cpp
  src/policy_checks.cpp src/segment_checks.cpp)
add_library(kinfuse::conformance ALIAS kinfuse_conformance)
target_include_directories(kinfuse_conformance PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
# yaml-cpp checks a driver's recording description; private to the library (not in its headers).
target_link_libraries(kinfuse_conformance PUBLIC kinfuse_sdk GTest::gtest
                                          PRIVATE yaml-cpp Threads::Threads)
set_target_properties(kinfuse_conformance PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME conformance)
kinfuse_warnings(kinfuse_conformance)

add_library(kinfuse_conformance_allocation_hooks INTERFACE)
add_library(kinfuse::conformance_allocation_hooks ALIAS kinfuse_conformance_allocation_hooks)
target_sources(kinfuse_conformance_allocation_hooks INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src/allocation_hooks.cpp>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_DATADIR}/kinfuse/conformance/allocation_hooks.cpp>)
target_link_libraries(kinfuse_conformance_allocation_hooks INTERFACE kinfuse_conformance)
set_target_properties(kinfuse_conformance_allocation_hooks PROPERTIES
  EXPORT_NAME conformance_allocation_hooks)

# The `kinfuse` tool (tools/, added later) runs the suite in-process: link it once it exists.
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL
  _kinfuse_link_conformance_into_tool)
function(_kinfuse_link_conformance_into_tool)
  if(TARGET kinfuse)
    target_link_libraries(kinfuse PRIVATE kinfuse_conformance_allocation_hooks)
  endif()
endfunction()
