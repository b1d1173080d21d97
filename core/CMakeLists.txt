# The host side: plugin loader and manifests, configuration, the kinematic-chain engine,
# recording writers and evaluation. It includes the SDK headers and loads plugins by name; it
# never includes a plugin's code. Sources live in core/src/<area>/, headers in
# core/include/kinfuse_core/ (private to the project: not installed as SDK).
file(GLOB_RECURSE KINFUSE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(kinfuse_core SHARED ${KINFUSE_CORE_SOURCES})
add_library(kinfuse::core ALIAS kinfuse_core)
target_include_directories(kinfuse_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kinfuse_core>)
target_link_libraries(kinfuse_core
  PUBLIC kinfuse_sdk
  PRIVATE Boost::boost Boost::filesystem yaml-cpp ${CMAKE_DL_LIBS})
target_compile_definitions(kinfuse_core PRIVATE
  KINFUSE_PLUGIN_SUBDIR="${KINFUSE_PLUGIN_SUBDIR}"
  KINFUSE_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}")
set_target_properties(kinfuse_core PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME core)
kinfuse_warnings(kinfuse_core)
