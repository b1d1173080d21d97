cmake_minimum_required(VERSION 3.25)
project(kinfuse VERSION 2.2.0 DESCRIPTION "Model-based EKF over kinematic chains" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KINFUSE_BUILD_TESTS "Build the test suite" ON)
option(KINFUSE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(KINFUSE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_program(KINFUSE_CCACHE ccache)
if(KINFUSE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${KINFUSE_CCACHE})
endif()

include(GNUInstallDirs)
# The build tree mirrors the install tree, so the tool finds its plugins the same way in both:
# <prefix>/bin/kinfuse and <prefix>/lib/kinfuse/plugins/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(KINFUSE_PLUGIN_SUBDIR ${CMAKE_INSTALL_LIBDIR}/kinfuse/plugins)
set(KINFUSE_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/${KINFUSE_PLUGIN_SUBDIR})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options filesystem)
find_package(yaml-cpp REQUIRED)

if(KINFUSE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings as errors on every target of ours (not on third-party code).
function(kinfuse_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()

# The shared recordings and docs (tests and validation read them in place, never copy them).
set(KINFUSE_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared CACHE PATH "The shared/ folder beside the checkout")

include(sdk/cmake/KinfusePluginHelpers.cmake)

add_subdirectory(sdk)
add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(tools)
add_subdirectory(python)  # the Python package (pybind11; option KINFUSE_BUILD_PYTHON)

if(KINFUSE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(KINFUSE_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()

include(cmake/KinfuseInstall.cmake)

# Everything a run needs and nothing of the tests: the tool and every in-tree plugin
# (`cmake --build --preset release --target kinfuse_runtime`, used by tools/demo.sh).
get_property(kinfuse_runtime_plugins GLOBAL PROPERTY KINFUSE_PLUGIN_TARGETS)
add_custom_target(kinfuse_runtime)
add_dependencies(kinfuse_runtime kinfuse kinfuse-manifest ${kinfuse_runtime_plugins})
