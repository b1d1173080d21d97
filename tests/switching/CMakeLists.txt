include(GoogleTest)

add_executable(test_switching test_policies.cpp test_switching_registry.cpp test_imu_stance.cpp)
target_link_libraries(test_switching PRIVATE kinfuse_switching_impl kinfuse_test_alloc_counter GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(test_switching PRIVATE
  KINFUSE_SWITCHING_MODULE="$<TARGET_FILE:kinfuse_switching>")
add_dependencies(test_switching kinfuse_switching)
kinfuse_warnings(test_switching)
gtest_discover_tests(test_switching PROPERTIES LABELS quick)

# End to end: configs/lower_body_7.yaml with imu_stance on a simulated walkway walk with its insole columns
# removed takes the contacts and the gait events from the foot IMUs (every heel strike and
# toe-off within 30 ms of the insoles' truth), says so in one note, and toe_off is refused.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND AND TARGET kinfuse)
add_test(NAME switching_shipped_chain_without_insoles_finds_events_from_the_foot_imus
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/imu_contacts_cli.py
          $<TARGET_FILE:kinfuse> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/imu_contacts)
set_tests_properties(switching_shipped_chain_without_insoles_finds_events_from_the_foot_imus
  PROPERTIES TIMEOUT 300)
endif()
