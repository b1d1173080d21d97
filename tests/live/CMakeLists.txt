# `kinfuse live` and `kinfuse replay` (docs/live.md): the datagram format, the jitter buffer and
# its faults, the UDP driver and publisher, and the commands end to end. Every socket is on
# 127.0.0.1; every wait and process is bounded.
include(GoogleTest)

add_executable(test_live_units test_live_datagram.cpp test_frame_assembler.cpp test_live_udp.cpp)
target_link_libraries(test_live_units PRIVATE kinfuse_udp kinfuse_test_alloc_counter
  GTest::gtest_main)
target_include_directories(test_live_units PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
kinfuse_warnings(test_live_units)
gtest_discover_tests(test_live_units DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${kinfuse_timeout_120}
  LABELS quick)

add_executable(test_live_cli test_live_cli.cpp)
target_link_libraries(test_live_cli PRIVATE kinfuse_udp GTest::gtest_main)
target_compile_definitions(test_live_cli PRIVATE
  KINFUSE_BINARY="$<TARGET_FILE:kinfuse>" KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KINFUSE_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/cli")
add_dependencies(test_live_cli kinfuse)
foreach(t IN ITEMS kinfuse_filters kinfuse_segments kinfuse_switching kinfuse_csv_driver
        kinfuse_simulate)
  if(TARGET ${t})
    add_dependencies(test_live_cli ${t})
  endif()
endforeach()
kinfuse_warnings(test_live_cli)
# g++ 12 reports a false -Wrestrict in "literal" + std::string at -O3 (GCC bug 105329).
target_compile_options(test_live_cli PRIVATE -Wno-restrict)
gtest_discover_tests(test_live_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${kinfuse_timeout_120})

# --lag (fixed-lag estimation) is refused with a message saying why: live runs causally.
add_test(NAME live_cli_lag_is_refused
  COMMAND kinfuse live --config ${PROJECT_SOURCE_DIR}/configs/lower_body_7.yaml
          --listen udp://127.0.0.1:0 --lag 0.1)
set_tests_properties(live_cli_lag_is_refused PROPERTIES
  PASS_REGULAR_EXPRESSION "--lag: kinfuse live runs the chain causally")
