# The host side, in four libraries, each above the ones it links:
#   kinfuse_engine  plugin loader and manifests, configuration, topologies, the kinematic-chain
#                   engine, gait events, assembling and running a recording (src/chain, config,
#                   events, loader, run): all that a program that only runs chains needs
#   kinfuse_io      recording and estimate writers, atomic files, the events file (src/io)
#   kinfuse_eval    scoring against references, compare, the plausibility checks and events
#                   file around `kinfuse run` (run_checks), the HTML / gnuplot report (src/eval)
#   kinfuse_calib   calibration from recorded motions, with the input check of kinfuse_eval (src/calib)
# They include the SDK headers and load plugins by name; they never include a plugin's code.
# Headers live in core/include/kinfuse_core/ (private to the project: not installed as SDK).
# kinfuse_core links every layer at once, for a program that wants them all.
function(kinfuse_host_library name export_name)
  add_library(${name} SHARED ${ARGN})
  add_library(kinfuse::${export_name} ALIAS ${name})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kinfuse_core>)
  set_target_properties(${name} PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME ${export_name})
  kinfuse_warnings(${name})
endfunction()

set(src ${CMAKE_CURRENT_SOURCE_DIR}/src)
file(GLOB KINFUSE_ENGINE_SOURCES CONFIGURE_DEPENDS ${src}/chain/*.cpp ${src}/config/*.cpp
  ${src}/events/*.cpp ${src}/loader/*.cpp ${src}/offline/*.cpp ${src}/run/*.cpp)
kinfuse_host_library(kinfuse_engine engine ${KINFUSE_ENGINE_SOURCES})
target_link_libraries(kinfuse_engine
  PUBLIC kinfuse_sdk
  PRIVATE Boost::boost Boost::filesystem yaml-cpp ${CMAKE_DL_LIBS})
target_compile_definitions(kinfuse_engine PRIVATE
  KINFUSE_PLUGIN_SUBDIR="${KINFUSE_PLUGIN_SUBDIR}"
  KINFUSE_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}")

file(GLOB KINFUSE_IO_SOURCES CONFIGURE_DEPENDS ${src}/io/*.cpp)
kinfuse_host_library(kinfuse_io io ${KINFUSE_IO_SOURCES})
target_link_libraries(kinfuse_io PUBLIC kinfuse_engine)

file(GLOB KINFUSE_EVAL_SOURCES CONFIGURE_DEPENDS ${src}/eval/*.cpp)
kinfuse_host_library(kinfuse_eval eval ${KINFUSE_EVAL_SOURCES})
target_link_libraries(kinfuse_eval PUBLIC kinfuse_engine kinfuse_io)

file(GLOB KINFUSE_CALIB_SOURCES CONFIGURE_DEPENDS ${src}/calib/*.cpp)
kinfuse_host_library(kinfuse_calib calib ${KINFUSE_CALIB_SOURCES})
target_link_libraries(kinfuse_calib PUBLIC kinfuse_engine kinfuse_eval)  # the input check (eval/input_check)

add_library(kinfuse_core INTERFACE)
add_library(kinfuse::core ALIAS kinfuse_core)
target_link_libraries(kinfuse_core INTERFACE kinfuse_engine kinfuse_io kinfuse_eval kinfuse_calib)
