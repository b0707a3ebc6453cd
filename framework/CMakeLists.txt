add_library(semesh SHARED
  src/calibration.cpp
  src/camera_model.cpp
  src/class_table.cpp
  src/config.cpp
  src/deskew.cpp
  src/errors.cpp
  src/event_reader.cpp
  src/log.cpp
  src/map_io.cpp
  src/params.cpp
  src/pcd_check.cpp
  src/pipeline_build.cpp
  src/pipeline_run.cpp
  src/ply.cpp
  src/mesh_export.cpp
  src/point_fields.cpp
  src/plugin_registry.cpp
  src/progress.cpp
  src/report.cpp
  src/scan_processor.cpp
  src/stages.cpp
  src/stamped_files.cpp
  src/text_match.cpp
  src/trajectory.cpp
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
  SEMESH_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${SEMESH_PLUGIN_SUBDIR}"
  SEMESH_LIBRARY_VERSION="${PROJECT_VERSION}")
set_target_properties(semesh PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
semesh_set_warnings(semesh)

install(TARGETS semesh EXPORT semeshTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/semesh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
