# kinfuse_add_plugin(<target>
#                    SOURCES <file>...
#                    [LINK_LIBRARIES <lib>...]
#                    [OUTPUT_DIRECTORY <dir>]
#                    [INSTALL_DESTINATION <dir>]
#                    [NO_MANIFEST]
#                    [NO_INSTALL]
#                    [TEST])
#
# Builds a kinfuse plugin library: a shared module compiled with hidden visibility (only the
# registry symbol `kinfuse_plugin_library_v1` is exported), linked against the SDK, with the SDK
# version stamped in through the SDK headers. After each link a manifest `<file>.kinfuse.yaml`
# is written next to the library by `kinfuse-manifest`, which reads the library's own registry,
# so the manifest and the factories cannot disagree. The host discovers plugins by reading
# manifests only; it loads a library when one of its classes is first used.
#
# Install rules: `cmake --install` puts the library and its manifest side by side into
# INSTALL_DESTINATION, by default `${KINFUSE_PLUGIN_SUBDIR}` under the install prefix — the
# folder the kinfuse tool searches last, `<prefix>/lib/kinfuse/plugins` (the exact relative path
# comes from the installed kinfuse package). The loader's search order is: $KINFUSE_PLUGIN_PATH
# (colon separated), the topology's `plugin_paths`, --plugin-path, then
# `<dir of the kinfuse executable>/../${KINFUSE_PLUGIN_SUBDIR}`. So either install into the kinfuse
# prefix itself (`cmake --install build --prefix <kinfuse prefix>`: found with no setting), or into
# a prefix of your own and put `<your prefix>/${KINFUSE_PLUGIN_SUBDIR}` on KINFUSE_PLUGIN_PATH.
# The manifest names its library relative to its own folder, so the pair moves together. The SDK
# library needs no RPATH: it is already loaded in any kinfuse host, and the dynamic loader reuses
# it. NO_INSTALL (and TEST) adds no install rules.
#
# Every plugin target is appended to the global property KINFUSE_PLUGIN_TARGETS (the kinfuse
# tree runs the conformance suite on each); TEST marks a plugin that exists for the tests only:
# it goes to KINFUSE_TEST_PLUGIN_TARGETS instead and is never installed.
#
# Works in the kinfuse source tree and, after find_package(kinfuse), in an outside project.
function(kinfuse_add_plugin target)
  cmake_parse_arguments(ARG "NO_MANIFEST;NO_INSTALL;TEST" "OUTPUT_DIRECTORY;INSTALL_DESTINATION"
                        "SOURCES;LINK_LIBRARIES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "kinfuse_add_plugin(${target}): SOURCES is required")
  endif()
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET kinfuse_sdk)
    target_link_libraries(${target} PRIVATE kinfuse_sdk ${ARG_LINK_LIBRARIES})
  else()
    target_link_libraries(${target} PRIVATE kinfuse::sdk ${ARG_LINK_LIBRARIES})
  endif()
  set(out_dir ${ARG_OUTPUT_DIRECTORY})
  if(NOT out_dir)
    if(DEFINED KINFUSE_PLUGIN_OUTPUT_DIR)
      set(out_dir ${KINFUSE_PLUGIN_OUTPUT_DIR})
    else()
      set(out_dir ${CMAKE_CURRENT_BINARY_DIR})
    endif()
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${out_dir})
  if(COMMAND kinfuse_warnings)
    kinfuse_warnings(${target})
  endif()
  # Refuse undefined symbols at link time rather than at load time.
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  if(ARG_TEST)
    set_property(GLOBAL APPEND PROPERTY KINFUSE_TEST_PLUGIN_TARGETS ${target})
  else()
    set_property(GLOBAL APPEND PROPERTY KINFUSE_PLUGIN_TARGETS ${target})
  endif()
  if(ARG_NO_MANIFEST)
    set_target_properties(${target} PROPERTIES KINFUSE_NO_MANIFEST TRUE)
  endif()
  if(NOT ARG_NO_MANIFEST)
    if(TARGET kinfuse-manifest OR TARGET kinfuse_sdk)
      # In the kinfuse tree the tool may be defined after the plugins (tools/ comes later):
      # both the generator expression and the dependency are resolved at generate time.
      set(tool $<TARGET_FILE:kinfuse-manifest>)
      add_dependencies(${target} kinfuse-manifest)
    elseif(TARGET kinfuse::manifest)
      set(tool $<TARGET_FILE:kinfuse::manifest>)
    else()
      message(FATAL_ERROR "kinfuse_add_plugin(${target}): the kinfuse-manifest tool is not "
                          "available (find_package(kinfuse) first)")
    endif()
    add_custom_command(TARGET ${target} POST_BUILD
      COMMAND ${tool} $<TARGET_FILE:${target}> $<TARGET_FILE:${target}>.kinfuse.yaml
      COMMENT "Writing manifest of plugin library ${target}"
      VERBATIM)
  endif()
  if(NOT ARG_TEST AND NOT ARG_NO_INSTALL)
    set(destination ${ARG_INSTALL_DESTINATION})
    if(NOT destination)
      if(DEFINED KINFUSE_PLUGIN_SUBDIR)
        set(destination ${KINFUSE_PLUGIN_SUBDIR})
      else()
        set(destination lib/kinfuse/plugins)
      endif()
    endif()
    set_target_properties(${target} PROPERTIES KINFUSE_INSTALL_DESTINATION ${destination})
    install(TARGETS ${target} LIBRARY DESTINATION ${destination})
    if(NOT ARG_NO_MANIFEST)
      install(FILES $<TARGET_FILE:${target}>.kinfuse.yaml DESTINATION ${destination})
    endif()
  endif()
endfunction()
