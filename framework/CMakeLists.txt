add_library(semesh SHARED
  src/calibration.cpp
  src/camera_model.cpp
  src/class_table.cpp
  src/host/config.cpp
  src/host/pipeline_vars.cpp
  src/util/atomic_file.cpp
  src/util/deskew.cpp
  src/util/grouped_points.cpp
  src/util/image_codec.cpp
  src/util/kitti_sequence.cpp
  src/util/local_map.cpp
  src/util/malloc_tuning.cpp
  src/util/memory.cpp
  src/errors.cpp
  src/host/event_reader.cpp
  src/log.cpp
  src/host/map_io.cpp
  src/params.cpp
  src/util/pcd_check.cpp
  src/host/pipeline_build.cpp
  src/host/pipeline_run.cpp
  src/host/run_summary.cpp
  src/util/ply.cpp
  src/util/png_direct.cpp
  src/util/mesh_export.cpp
  src/util/number_text.cpp
  src/util/point_fields.cpp
  src/host/plugin_registry.cpp
  src/host/progress.cpp
  src/report.cpp
  src/host/scan_processor.cpp
  src/host/uncertainty_feed.cpp
  src/stages.cpp
  src/util/stamped_files.cpp
  src/util/text_match.cpp
  src/util/trajectory.cpp
  src/yaml_file.cpp
)
add_library(semesh::semesh ALIAS semesh)
target_include_directories(semesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# src/ holds the library's private headers (yaml_file.hpp, host/progress.hpp, ...).
target_include_directories(semesh PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(semesh SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(semesh
  PUBLIC Eigen3::Eigen yaml-cpp Boost::filesystem opencv_core nlohmann_json::nlohmann_json
         ${PCL_COMMON_LIBRARIES} Threads::Threads
  PRIVATE ${CMAKE_DL_LIBS} PNG::PNG JPEG::JPEG PkgConfig::LIBDEFLATE)
target_compile_definitions(semesh PRIVATE
  SEMESH_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${SEMESH_PLUGIN_SUBDIR}"
  SEMESH_LIBRARY_VERSION="${PROJECT_VERSION}")
set_target_properties(semesh PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
semesh_set_warnings(semesh)

install(TARGETS semesh EXPORT semeshTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/semesh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
