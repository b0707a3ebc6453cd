# semesh_add_plugin(<name> SOURCES <files...> [LIBRARIES <targets...>]
#                   [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
#
# Builds a semesh plugin: a MODULE library named semesh_plugin_<name> that links the
# semesh framework. Inside the semesh source tree it lands beside the other plugins in
# the build tree and installs to <prefix>/lib/semesh/plugins; in an out-of-tree project
# it lands in that project's build folder (point SEMESH_PLUGIN_PATH at it) and installs
# to the same relative place under that project's prefix.
function(semesh_add_plugin name)
  cmake_parse_arguments(ARG "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  set(target semesh_plugin_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET semesh)
    target_link_libraries(${target} PRIVATE semesh ${ARG_LIBRARIES})
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SEMESH_PLUGIN_BUILD_DIR})
  else()
    target_link_libraries(${target} PRIVATE semesh::semesh ${ARG_LIBRARIES})
  endif()
  # Plugins export exactly one symbol (the descriptor); everything else stays private.
  set_target_properties(${target} PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(COMMAND semesh_set_warnings)
    semesh_set_warnings(${target})
  endif()
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY})
  endif()
  if(NOT ARG_NO_INSTALL)
    include(GNUInstallDirs)
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/semesh/plugins)
  endif()
endfunction()

# semesh_plugin_testing(<name> <header>)
#
# Declares <header> (in the plugin's folder) as the one door through which tests reach
# the plugin's internals: an INTERFACE target semesh_plugin_<name>_testing whose include
# folder is the plugin's own. A test links it and includes only <header>.
function(semesh_plugin_testing name header)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${header})
    message(FATAL_ERROR "semesh_plugin_testing(${name}): no ${header} in ${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  add_library(semesh_plugin_${name}_testing INTERFACE)
  target_include_directories(semesh_plugin_${name}_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  if(TARGET semesh)
    target_link_libraries(semesh_plugin_${name}_testing INTERFACE semesh)
  endif()
endfunction()
