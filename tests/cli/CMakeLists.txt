# The estimation modes on the command line, end to end through the kinfuse executable: `kinfuse
# run --offline` / `--lag S` on short simulated walks, the `mode:` / `lag_s:` keys and their
# errors, and a compare variant with `mode=offline`.
include(GoogleTest)

add_executable(test_offline_cli test_offline_cli.cpp)
target_link_libraries(test_offline_cli PRIVATE GTest::gtest_main)
target_compile_definitions(test_offline_cli PRIVATE
  KINFUSE_EXE="$<TARGET_FILE:kinfuse>"
  KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_offline_cli kinfuse kinfuse_filters kinfuse_segments kinfuse_switching
                 kinfuse_csv_driver kinfuse_simulate)
kinfuse_warnings(test_offline_cli)
gtest_discover_tests(test_offline_cli PROPERTIES TIMEOUT ${kinfuse_timeout_300})
