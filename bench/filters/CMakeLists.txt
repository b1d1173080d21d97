# ns per step of each Filter plugin on a swinging-segment input (release build).
add_executable(kinfuse_filters_bench filters_bench.cpp)
target_include_directories(kinfuse_filters_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/filters)
target_link_libraries(kinfuse_filters_bench PRIVATE kinfuse_filters_impl benchmark::benchmark)
kinfuse_warnings(kinfuse_filters_bench)
