add_library(semesh SHARED
  src/calibration.cpp
  src/config.cpp
  src/errors.cpp
  src/event_reader.cpp
  src/log.cpp
  src/params.cpp
  src/pipeline_build.cpp
  src/pipeline_run.cpp
  src/plugin_registry.cpp
  src/progress.cpp
  src/report.cpp
  src/scan_processor.cpp
  src/stages.cpp
  src/text_match.cpp
  src/yaml_file.cpp
)
add_library(semesh::semesh ALIAS semesh)
target_include_directories(semesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(semesh SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(semesh
  PUBLIC Eigen3::Eigen yaml-cpp Boost::filesystem opencv_core nlohmann_json::nlohmann_json
         ${PCL_COMMON_LIBRARIES} Threads::Threads
  PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(semesh PRIVATE
  SEMESH_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${SEMESH_PLUGIN_SUBDIR}")
set_target_properties(semesh PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
semesh_set_warnings(semesh)

add_executable(semesh_cli
  cli/main.cpp
  cli/cmd_plugins.cpp
  cli/cmd_run.cpp
)
set_target_properties(semesh_cli PROPERTIES OUTPUT_NAME semesh)
target_link_libraries(semesh_cli PRIVATE semesh)
target_compile_definitions(semesh_cli PRIVATE SEMESH_VERSION_STRING="${PROJECT_VERSION}")
semesh_set_warnings(semesh_cli)

install(TARGETS semesh EXPORT semeshTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS semesh_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/semesh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
