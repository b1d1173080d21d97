# Smoothed runs (core/include/kinfuse_core/offline.hpp): offline and fixed-lag estimation with
# the in-tree filter plugins on analytic motions with known answers.
include(GoogleTest)
add_executable(test_offline test_offline.cpp)
target_include_directories(test_offline PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/include)
target_link_libraries(test_offline PRIVATE kinfuse_engine kinfuse_test_alloc_counter
  GTest::gtest_main)
target_compile_definitions(test_offline PRIVATE KINFUSE_PLUGIN_OUTPUT_DIR="${KINFUSE_PLUGIN_OUTPUT_DIR}")
foreach(t kinfuse_filters kinfuse_segments kinfuse_switching)
  if(TARGET ${t})
    add_dependencies(test_offline ${t})
  endif()
endforeach()
kinfuse_warnings(test_offline)
gtest_discover_tests(test_offline DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)
