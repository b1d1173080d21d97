# The csv driver: reading time on the shared recordings of ../shared/data (each file opened and
# read to its last row; a missing file is reported as skipped), and the time to open headers of
# ever more columns (planned in linear time: Google Benchmark fits the complexity).
add_executable(bench_csv csv_bench.cpp)
target_link_libraries(bench_csv PRIVATE kinfuse_csv_driver_impl benchmark::benchmark)
target_compile_definitions(bench_csv PRIVATE KINFUSE_SHARED_DIR="${KINFUSE_SHARED_DIR}")
target_include_directories(bench_csv PRIVATE ${PROJECT_SOURCE_DIR}/tests/csv_driver)
kinfuse_warnings(bench_csv)
# g++ 12 reports a false -Wrestrict in "literal" + std::string at -O3 (GCC bug 105329).
target_compile_options(bench_csv PRIVATE -Wno-restrict)
