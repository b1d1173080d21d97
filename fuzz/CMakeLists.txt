# libFuzzer targets: the recording CSV reader, the topology / description / manifest
# readers, `--set` parsing, the live datagram decoder with its jitter buffer and the
# vendor-export parsers (MT Manager, APDM CSV, Movella DOT). A project of its own, built by
# tools/fuzz.sh with clang and
# -fsanitize=fuzzer,address,undefined in its own build folder (build/fuzz); it compiles only the
# parser sources it needs, not the whole project, so it builds in seconds and caches well.
cmake_minimum_required(VERSION 3.25)
project(kinfuse_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# Assertions stay on (no NDEBUG: Eigen's and ours are part of what fuzzing checks); -O1 is
# libFuzzer's usual trade between speed and precise reports.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")
find_program(KINFUSE_CCACHE ccache)
if(KINFUSE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${KINFUSE_CCACHE})
endif()

get_filename_component(src ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(yaml-cpp REQUIRED)

file(STRINGS ${src}/CMakeLists.txt project_line REGEX "^project\\(kinfuse VERSION")
string(REGEX MATCH "VERSION ([0-9]+)\\.([0-9]+)\\.([0-9]+)" _ "${project_line}")
set(kinfuse_VERSION_MAJOR ${CMAKE_MATCH_1})
set(kinfuse_VERSION_MINOR ${CMAKE_MATCH_2})
set(kinfuse_VERSION_PATCH ${CMAKE_MATCH_3})
set(kinfuse_VERSION ${CMAKE_MATCH_1}.${CMAKE_MATCH_2}.${CMAKE_MATCH_3})
configure_file(${src}/sdk/include/kinfuse/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/kinfuse/version.hpp @ONLY)

set(fuzz_flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
               -fno-omit-frame-pointer -g)

# The parser code under test, compiled once with coverage and sanitizers.
add_library(kinfuse_fuzz_parsers STATIC
  ${src}/sdk/src/errors.cpp ${src}/sdk/src/interfaces.cpp ${src}/sdk/src/names.cpp
  ${src}/sdk/src/params.cpp ${src}/sdk/src/smoothing.cpp
  ${src}/core/src/config/config.cpp ${src}/core/src/config/yaml_guard.cpp
  ${src}/core/src/chain/topology.cpp ${src}/core/src/chain/topology_fields.cpp
  ${src}/core/src/offline/smoothing_options.cpp
  ${src}/core/src/chain/topology_description.cpp ${src}/core/src/chain/topology_override.cpp
  ${src}/core/src/chain/topology_check.cpp
  ${src}/core/src/loader/manifest.cpp ${src}/core/src/loader/library.cpp
  ${src}/core/src/run/output_guard.cpp
  ${src}/plugins/drivers/csv/src/csv_columns.cpp ${src}/plugins/drivers/csv/src/column_plan.cpp
  ${src}/plugins/drivers/csv/src/line_reader.cpp
  ${src}/plugins/drivers/csv/src/csv_driver.cpp
  ${src}/plugins/drivers/udp/src/frame_assembler.cpp)
target_include_directories(kinfuse_fuzz_parsers PUBLIC
  ${src}/sdk/include ${CMAKE_CURRENT_BINARY_DIR}/include ${src}/core/include
  ${src}/plugins/drivers/csv/include ${src}/plugins/drivers/udp/include)
target_compile_definitions(kinfuse_fuzz_parsers PUBLIC
  KINFUSE_FUZZ_SOURCE_DIR="${src}" KINFUSE_PLUGIN_SUBDIR="lib/kinfuse/plugins"
  KINFUSE_INSTALL_BINDIR="bin")
target_compile_options(kinfuse_fuzz_parsers PUBLIC ${fuzz_flags})
target_link_libraries(kinfuse_fuzz_parsers PUBLIC Eigen3::Eigen Boost::boost Boost::filesystem
  yaml-cpp ${CMAKE_DL_LIBS})

# The vendor-export parsers (SDK only: no HDF5 here, the .h5 reader is not fuzzed).
add_library(kinfuse_fuzz_vendor STATIC
  ${src}/plugins/drivers/vendor_common/src/text.cpp
  ${src}/plugins/drivers/vendor_common/src/frames.cpp
  ${src}/plugins/drivers/vendor_common/src/track_recording.cpp
  ${src}/plugins/drivers/xsens_mt/src/mt_export.cpp
  ${src}/plugins/drivers/apdm/src/apdm_csv.cpp
  ${src}/plugins/drivers/movella_dot/src/movella_dot_driver.cpp)
target_include_directories(kinfuse_fuzz_vendor PUBLIC
  ${src}/plugins/drivers/vendor_common/include ${src}/plugins/drivers/xsens_mt/include
  ${src}/plugins/drivers/apdm/include ${src}/plugins/drivers/movella_dot/include)
target_link_libraries(kinfuse_fuzz_vendor PUBLIC kinfuse_fuzz_parsers)

foreach(t csv topology description manifest set live vendor)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE kinfuse_fuzz_parsers)
  if(t STREQUAL "vendor")
    target_link_libraries(fuzz_${t} PRIVATE kinfuse_fuzz_vendor)
  endif()
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
