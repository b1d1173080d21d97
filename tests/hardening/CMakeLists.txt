# Hardening tests: bounded YAML, sensor ranges and filter recovery, plugin library
# checks before dlopen, signals and the command line, and the inputs found by fuzzing
# (fuzz/regressions, replayed through the same entry points as the fuzz targets).
include(GoogleTest)

add_executable(test_hardening test_yaml_guard.cpp test_filter_health.cpp test_library_checks.cpp
  test_signals_and_cli.cpp test_nothing_silent.cpp)
target_include_directories(test_hardening PRIVATE ${PROJECT_SOURCE_DIR}/core/src/chain)
target_link_libraries(test_hardening PRIVATE kinfuse_engine GTest::gtest_main)
target_compile_definitions(test_hardening PRIVATE
  KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KINFUSE_PLUGIN_OUTPUT_DIR="${KINFUSE_PLUGIN_OUTPUT_DIR}"
  KINFUSE_BINARY="$<TARGET_FILE:kinfuse>")
add_dependencies(test_hardening kinfuse kinfuse_segments kinfuse_filters kinfuse_switching
  kinfuse_csv_driver kinfuse_simulate)
kinfuse_warnings(test_hardening)
# g++ 12 reports a false -Wrestrict in "literal" + std::string at -O3 (GCC bug 105329).
target_compile_options(test_hardening PRIVATE -Wno-restrict)
gtest_discover_tests(test_hardening DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${kinfuse_timeout_300} LABELS quick)

# The fuzz targets' entry points replayed on their seed corpus and on every input that once
# crashed them (fuzz/regressions/<target>/), in the normal build: a regression fails the test.
foreach(t csv topology description manifest set live)
  add_executable(fuzz_replay_${t} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${t}.cpp
    ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_include_directories(fuzz_replay_${t} PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
  target_compile_definitions(fuzz_replay_${t} PRIVATE KINFUSE_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fuzz_replay_${t} PRIVATE kinfuse_engine kinfuse_csv_driver_impl kinfuse_udp)
  kinfuse_warnings(fuzz_replay_${t})
  add_test(NAME hardening.fuzz_replay_${t}
    COMMAND fuzz_replay_${t} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${t}
            ${PROJECT_SOURCE_DIR}/fuzz/regressions/${t})
  set_tests_properties(hardening.fuzz_replay_${t} PROPERTIES PASS_REGULAR_EXPRESSION "inputs replayed")
endforeach()

# The input check through the command line: a simulated walk with one mistake applied per test
# (units, time, mounting, wiring, provenance), and no warning on clean walks or real recordings.
add_executable(test_input_check test_input_check.cpp)
target_compile_definitions(test_input_check PRIVATE
  KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KINFUSE_SHARED_DIR="${KINFUSE_SHARED_DIR}"
  KINFUSE_BINARY="$<TARGET_FILE:kinfuse>")
target_link_libraries(test_input_check PRIVATE GTest::gtest_main)
add_dependencies(test_input_check kinfuse kinfuse_segments kinfuse_filters kinfuse_switching
  kinfuse_csv_driver kinfuse_simulate)
kinfuse_warnings(test_input_check)
target_compile_options(test_input_check PRIVATE -Wno-restrict)
gtest_discover_tests(test_input_check DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${kinfuse_timeout_300})

# The joint-centre check of the input check on an exact two-segment motion.
add_executable(test_joint_centre_check test_joint_centre_check.cpp)
target_link_libraries(test_joint_centre_check PRIVATE kinfuse_eval GTest::gtest_main)
kinfuse_warnings(test_joint_centre_check)
gtest_discover_tests(test_joint_centre_check DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)
