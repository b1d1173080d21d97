# Run assembly (core/src/run): description precedence, driver choice and parameters, plugin
# search path, the single-IMU default and the messages of a mistyped configuration, on the
# in-tree plugins and small generated recordings.
include(GoogleTest)

add_executable(test_run_assembly test_run_assembly.cpp)
target_link_libraries(test_run_assembly PRIVATE kinfuse_core GTest::gtest_main)
target_compile_definitions(test_run_assembly PRIVATE
  KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KINFUSE_PLUGIN_OUTPUT_DIR="${KINFUSE_PLUGIN_OUTPUT_DIR}")
foreach(t IN ITEMS kinfuse_filters kinfuse_segments kinfuse_switching kinfuse_csv_driver)
  if(TARGET ${t})
    add_dependencies(test_run_assembly ${t})
  endif()
endforeach()
kinfuse_warnings(test_run_assembly)
gtest_discover_tests(test_run_assembly DISCOVERY_TIMEOUT 60)
