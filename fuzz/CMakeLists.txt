# Fuzzing the parsers of outside input (see fuzz_targets.hpp). The targets library is
# built in every build: the test suite replays the seeds and the kept findings through it.
# With SEMESH_FUZZ=ON (clang; scripts/fuzz.sh sets it up) each target also becomes a
# libFuzzer executable fuzz_<target>.
add_library(semesh_fuzz_targets STATIC fuzz_targets.cpp)
target_include_directories(semesh_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(semesh_fuzz_targets PUBLIC semesh semesh_eval opencv_core)
semesh_set_warnings(semesh_fuzz_targets)

if(TARGET semesh_sim)
  add_library(semesh_fuzz_seeds STATIC fuzz_seeds.cpp)
  target_include_directories(semesh_fuzz_seeds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(semesh_fuzz_seeds PUBLIC semesh_fuzz_targets semesh_sim ${PCL_IO_LIBRARIES})
  semesh_set_warnings(semesh_fuzz_seeds)
  add_executable(semesh_fuzz_seeds_tool seeds_main.cpp)
  set_target_properties(semesh_fuzz_seeds_tool PROPERTIES OUTPUT_NAME semesh_fuzz_seeds)
  target_link_libraries(semesh_fuzz_seeds_tool PRIVATE semesh_fuzz_seeds)
endif()

if(SEMESH_FUZZ)
  set(SEMESH_FUZZ_TARGETS pipeline_yaml calibration pointcloud2 coco_panoptic ply pcd map)
  add_custom_target(fuzz_all)
  foreach(t ${SEMESH_FUZZ_TARGETS})
    add_executable(fuzz_${t} libfuzzer_main.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE SEMESH_FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE semesh_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
  add_dependencies(fuzz_all semesh_plugin_coco_panoptic)
endif()
