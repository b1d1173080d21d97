# Chain engine tests.
#  test_chain_engine  — topology parsing/checks, propagation, reversal, writers, run_recording;
#                       uses only this folder's test plugins (test_oracle, test_rigid, test_root)
#                       and, for the model_ekf cases, the in-tree filter plugins.
#  test_chain_real    — the shipped configs on the shared recordings (diodem_arm, repoimu) and
#                       bad recordings through the `kinfuse run` binary; needs the in-tree
#                       plugins (filters, segments, switching, csv driver).
include(GoogleTest)

# The test-only plugins, in their own directory so that `kinfuse plugins` never lists them.
set(KINFUSE_CHAIN_TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/plugins)
kinfuse_add_plugin(kinfuse_chain_test_plugins SOURCES test_plugins.cpp
  OUTPUT_DIRECTORY ${KINFUSE_CHAIN_TEST_PLUGIN_DIR} TEST)
target_include_directories(kinfuse_chain_test_plugins PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

set(chain_plugin_targets kinfuse_filters kinfuse_segments kinfuse_switching kinfuse_csv_driver)

add_executable(test_chain_engine test_topology.cpp test_propagation.cpp test_writers_run.cpp
  test_joint_constraints.cpp test_mag_auto.cpp test_mag_consistency.cpp)
target_include_directories(test_chain_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/support/include)
target_link_libraries(test_chain_engine PRIVATE kinfuse_engine kinfuse_io GTest::gtest_main)
target_compile_definitions(test_chain_engine PRIVATE
  KINFUSE_CHAIN_TEST_PLUGIN_DIR="${KINFUSE_CHAIN_TEST_PLUGIN_DIR}"
  KINFUSE_PLUGIN_OUTPUT_DIR="${KINFUSE_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_chain_engine kinfuse_chain_test_plugins)
foreach(t IN LISTS chain_plugin_targets)
  if(TARGET ${t})
    add_dependencies(test_chain_engine ${t})
  endif()
endforeach()
kinfuse_warnings(test_chain_engine)
gtest_discover_tests(test_chain_engine DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)

add_executable(test_chain_real test_real_chains.cpp test_bad_recordings.cpp test_step_alloc.cpp
  test_contacts.cpp)
target_include_directories(test_chain_real PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/support/include)
target_link_libraries(test_chain_real PRIVATE kinfuse_engine kinfuse_test_alloc_counter
  GTest::gtest_main)
target_compile_definitions(test_chain_real PRIVATE
  KINFUSE_SHARED_DIR="${KINFUSE_SHARED_DIR}"
  KINFUSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  KINFUSE_PLUGIN_OUTPUT_DIR="${KINFUSE_PLUGIN_OUTPUT_DIR}"
  KINFUSE_BINARY="$<TARGET_FILE:kinfuse>")
add_dependencies(test_chain_real kinfuse)
foreach(t IN LISTS chain_plugin_targets)
  if(TARGET ${t})
    add_dependencies(test_chain_real ${t})
  endif()
endforeach()
kinfuse_warnings(test_chain_real)
gtest_discover_tests(test_chain_real DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)

# The engine-as-a-library example (examples/engine_loop), built here until the top level adds
# examples/; a test runs it on a shared recording.
if(NOT TARGET kinfuse_engine_loop)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples/engine_loop ${PROJECT_BINARY_DIR}/examples/engine_loop)
endif()
kinfuse_add_shared_test(NAME chain_example_engine_loop_runs_diodem_arm
  NEEDS ${KINFUSE_SHARED_DIR}/data/diodem_arm/trial1.csv
  COMMAND $<TARGET_FILE:kinfuse_engine_loop> ${PROJECT_SOURCE_DIR}/configs/diodem_arm.yaml
          ${KINFUSE_SHARED_DIR}/data/diodem_arm/trial1.csv)
set_tests_properties(chain_example_engine_loop_runs_diodem_arm PROPERTIES
  PASS_REGULAR_EXPRESSION "2650 steps")
