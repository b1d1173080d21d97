# Shared test support: the counting global allocator (one object library, linked into every test
# executable that asserts "no allocation").
add_library(kinfuse_test_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(kinfuse_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
kinfuse_warnings(kinfuse_test_alloc_counter)
