include(GoogleTest)

# Plugins that exist only for the tests: built beside the tests, never installed, found
# through SEMESH_PLUGIN_PATH, so a user's `semesh plugins` never lists them.
set(SEMESH_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test_plugins)
foreach(p test_source test_odometry test_exporter test_observer test_liar)
  semesh_add_plugin(${p} SOURCES fake_plugins/${p}.cpp OUTPUT_DIRECTORY ${SEMESH_TEST_PLUGIN_DIR} NO_INSTALL)
endforeach()
semesh_add_plugin(test_wrong_abi SOURCES fake_plugins/test_wrong_abi.cpp OUTPUT_DIRECTORY ${SEMESH_TEST_PLUGIN_DIR} NO_INSTALL)
target_compile_definitions(semesh_plugin_test_wrong_abi PRIVATE SEMESH_PLUGIN_ABI_OVERRIDE=0)

# ../shared sits beside the checkout, for developers and CI alike.
get_filename_component(SEMESH_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)

add_library(semesh_test_support INTERFACE)
target_include_directories(semesh_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(semesh_test_support INTERFACE
  SEMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SEMESH_BINARY_DIR="${CMAKE_BINARY_DIR}"
  SEMESH_SHARED_DIR="${SEMESH_SHARED_DIR}"
  SEMESH_TEST_PLUGIN_DIR="${SEMESH_TEST_PLUGIN_DIR}"
  SEMESH_CLI="$<TARGET_FILE:semesh_cli>")
target_link_libraries(semesh_test_support INTERFACE semesh GTest::gtest GTest::gtest_main)

# semesh_add_test(<name> <sources...> [LIBS <libs...>] [ENV <VAR=set:value>])
function(semesh_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS;ENV" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE semesh_test_support ${ARG_LIBS})
  semesh_set_warnings(${name})
  # ENV entries go through ENVIRONMENT_MODIFICATION (VAR=set:value): a second variable in
  # ENVIRONMENT would be split off as another property by gtest_discover_tests.
  set(props ENVIRONMENT "SEMESH_PLUGIN_PATH=${SEMESH_TEST_PLUGIN_DIR}")
  if(ARG_ENV)
    list(APPEND props ENVIRONMENT_MODIFICATION "${ARG_ENV}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${props})
endfunction()

semesh_add_test(test_framework
  framework/test_text_match.cpp
  framework/test_number_text.cpp
  framework/test_numeric.cpp
  framework/test_params.cpp
  framework/test_config_errors.cpp
  framework/test_pipeline_vars.cpp
  framework/test_class_table.cpp
  framework/test_atomic_file.cpp
  framework/test_memory.cpp
  framework/test_voxel_block_map.cpp
  framework/test_local_map.cpp
  framework/test_mesh_parts.cpp
  framework/test_spatial_key.cpp
  framework/test_plugins.cpp
  framework/test_pipeline.cpp
  framework/test_map_io.cpp)
add_dependencies(test_framework semesh_plugin_test_source semesh_plugin_test_odometry
  semesh_plugin_test_exporter semesh_plugin_test_observer semesh_plugin_test_liar semesh_plugin_test_wrong_abi)

semesh_add_test(test_calibration framework/test_calibration.cpp framework/test_image_codec.cpp LIBS opencv_core opencv_imgcodecs PNG::PNG)

semesh_add_test(test_cli apps/semesh/test_cli.cpp apps/semesh/test_bench_commands.cpp apps/semesh/test_batch.cpp
  apps/semesh/test_malloc_tuning.cpp)
add_dependencies(test_cli semesh_cli semesh_plugin_semantic_tsdf semesh_plugin_marching_cubes semesh_plugin_ply semesh_plugin_usd
  semesh_plugin_rosbag semesh_plugin_trajectory_file)

# The layering of docs/architecture.md on the source tree (which folder may include which,
# plugins in plugins/<stage>/<name>/).
add_test(NAME source_layout COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_layout.py ${CMAKE_SOURCE_DIR})

# The out-of-tree example plugin, built against an installed semesh.
add_test(NAME out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_plugin.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}/examples/custom_plugin)
set_tests_properties(out_of_tree_plugin PROPERTIES TIMEOUT 900)
# The README's install section: configs, models and plugins from an install prefix.
add_test(NAME install_works COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install.sh ${CMAKE_BINARY_DIR} ${SEMESH_PYTHON_EXECUTABLE})
set_tests_properties(install_works PROPERTIES TIMEOUT 900)
# semesh ablate and batch through a real single-node Slurm started by the test (skipped, exit 77, only
# where Slurm cannot start; the test says why).
add_test(NAME slurm_executor COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_executor.sh ${CMAKE_BINARY_DIR})
set_tests_properties(slurm_executor PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# The Python API (apps/python), tested in Python with Debian's pytest against the command
# line beside it (tests/python).
set(python_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "SEMESH_CLI=$<TARGET_FILE:semesh_cli>" "SEMESH_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    "SEMESH_PLUGIN_PATH=${SEMESH_TEST_PLUGIN_DIR}")
if(SEMESH_SANITIZE)
  # Python itself is not instrumented: the sanitizer runtimes must be loaded before it, and
  # the interpreter's own allocations at exit are not this project's leaks (the C++ tests
  # check ours).
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE ubsan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND python_env "LD_PRELOAD=${asan_runtime}:${ubsan_runtime}" "ASAN_OPTIONS=detect_leaks=0")
endif()
if(SEMESH_SANITIZE)
  # The install test ends with the installed Python package.
  set_tests_properties(install_works PROPERTIES ENVIRONMENT "LD_PRELOAD=${asan_runtime}:${ubsan_runtime};ASAN_OPTIONS=detect_leaks=0")
endif()
add_test(NAME python_api COMMAND ${SEMESH_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(python_api PROPERTIES TIMEOUT 900 ENVIRONMENT "${python_env}")

# Readers (rosbag, folder, masks, point layouts) and the simulator.
semesh_add_test(test_io framework/test_point_fields.cpp plugins/sources/rosbag/test_rosbag_source.cpp
  plugins/sources/folder/test_folder_source.cpp plugins/sources/folder/test_kitti_sequence.cpp plugins/masks/test_masks.cpp plugins/masks/onnx_segmenter/test_onnx_segmenter.cpp LIBS semesh_sim opencv_imgcodecs)
add_dependencies(test_io semesh_plugin_rosbag semesh_plugin_folder semesh_plugin_coco_panoptic semesh_plugin_label_image
  semesh_plugin_onnx_segmenter semesh_cli semesh_plugin_trajectory_file semesh_plugin_semantic_tsdf semesh_plugin_marching_cubes
  semesh_plugin_ply semesh_plugin_direct_projection semesh_plugin_test_observer)
semesh_add_test(test_sim libs/sim/test_simulator.cpp LIBS semesh_sim semesh_eval)

# End to end: the semesh command on simulated recordings.
semesh_add_test(test_e2e e2e/test_demo_pipeline.cpp e2e/test_persistence.cpp apps/semesh/test_validate.cpp apps/semesh/test_info.cpp
  LIBS semesh_sim)
add_dependencies(test_e2e semesh_cli semesh_plugin_rosbag semesh_plugin_coco_panoptic semesh_plugin_onnx_segmenter semesh_plugin_trajectory_file
  semesh_plugin_lio semesh_plugin_direct_projection semesh_plugin_mask_erosion semesh_plugin_boundary_distance
  semesh_plugin_depth_discontinuity semesh_plugin_semantic_tsdf semesh_plugin_uncertainty semesh_plugin_marching_cubes
  semesh_plugin_ply semesh_plugin_usd)

# Odometry: lio, lidar_odometry and trajectory evaluation.
semesh_add_test(test_odometry plugins/odometry/lio/test_lio.cpp plugins/odometry/lidar_odometry/test_lidar_odometry.cpp
  libs/eval/test_trajectory_eval.cpp LIBS semesh_sim semesh_eval)
add_dependencies(test_odometry semesh_plugin_lio semesh_plugin_lidar_odometry semesh_plugin_rosbag semesh_plugin_trajectory_file)

# Label transfer: camera models against OpenCV, direct projection and its filters.
semesh_add_test(test_transfer framework/test_camera_model.cpp plugins/transfer/direct_projection/test_direct_projection.cpp
  plugins/transfer/direct_projection/test_real_frames.cpp framework/test_pcd_binary.cpp
  LIBS opencv_calib3d opencv_imgcodecs ${PCL_IO_LIBRARIES})
add_dependencies(test_transfer semesh_plugin_direct_projection semesh_plugin_mask_erosion semesh_plugin_boundary_distance
  semesh_plugin_depth_discontinuity semesh_plugin_thin_segments)

# Integration: the label-aware TSDF.
semesh_add_test(test_integration plugins/integrators/semantic_tsdf/test_semantic_tsdf.cpp
  plugins/integrators/semantic_tsdf/test_semantic_tsdf_parallel.cpp
  plugins/integrators/semantic_tsdf/test_reference_integration.cpp plugins/integrators/semantic_tsdf/test_instances.cpp
  plugins/integrators/semantic_tsdf/test_label_consistency.cpp plugins/integrators/semantic_tsdf/test_facing_check.cpp
  plugins/integrators/semantic_tsdf/test_fine_level.cpp plugins/integrators/semantic_tsdf/test_fine_rays.cpp
  # The one plugin source compiled in: the parallel carving is held against its own serial use.
  ${PROJECT_SOURCE_DIR}/plugins/integrators/semantic_tsdf/fine_rays.cpp
  LIBS semesh_plugin_semantic_tsdf_testing semesh_bench_support TBB::tbb)
add_dependencies(test_integration semesh_plugin_semantic_tsdf)

semesh_add_test(test_mesh plugins/meshers/marching_cubes/test_marching_cubes.cpp
  plugins/meshers/marching_cubes/test_level_mesher.cpp plugins/exporters/test_exporters.cpp LIBS VTK::CommonDataModel TBB::tbb)
add_dependencies(test_mesh semesh_plugin_marching_cubes semesh_plugin_ply semesh_plugin_obj semesh_plugin_usd)

# Mesh evaluation (semesh eval mesh), against Open3D.
semesh_add_test(test_eval libs/eval/test_mesh_metrics.cpp libs/eval/test_surface_distance.cpp libs/eval/test_panoptic_metrics.cpp
  libs/eval/test_label_metrics.cpp
  apps/semesh/test_ablate.cpp apps/semesh/test_ablation_plots.cpp ${CMAKE_SOURCE_DIR}/apps/semesh/ablation_plots.cpp
  LIBS semesh_eval semesh_sim opencv_imgcodecs opencv_imgproc)
target_include_directories(test_eval PRIVATE ${CMAKE_SOURCE_DIR}/apps/semesh)
add_dependencies(test_eval semesh_cli semesh_plugin_marching_cubes semesh_plugin_semantic_tsdf semesh_plugin_ply semesh_plugin_usd
  semesh_plugin_rosbag semesh_plugin_trajectory_file)

semesh_add_test(test_uncertainty plugins/uncertainty/uncertainty/test_uncertainty.cpp LIBS semesh_plugin_uncertainty_testing)
add_dependencies(test_uncertainty semesh_plugin_uncertainty semesh_plugin_semantic_tsdf semesh_plugin_marching_cubes)

# Viewers: colouring and file loading (no display), rendering under a private Xvfb.
# Under the sanitizers, leak checking is off for these (AddressSanitizer and UBSan stay on):
# Mesa's OpenGL driver is unloaded at exit with caches LeakSanitizer then cannot name.
set(SEMESH_VIEW_TEST_ENV "")
if(SEMESH_SANITIZE)
  set(SEMESH_VIEW_TEST_ENV "ASAN_OPTIONS=set:detect_leaks=0:strict_string_checks=1")
endif()
semesh_add_test(test_view libs/viewer/test_colouring.cpp libs/viewer/test_rendering.cpp
  LIBS semesh_plugin_vtk_viewer_testing semesh_view semesh_sim opencv_imgcodecs opencv_imgproc ENV ${SEMESH_VIEW_TEST_ENV})
vtk_module_autoinit(TARGETS test_view MODULES ${VTK_LIBRARIES})
add_dependencies(test_view semesh_cli semesh_plugin_vtk_viewer semesh_plugin_rosbag semesh_plugin_trajectory_file
  semesh_plugin_coco_panoptic semesh_plugin_direct_projection semesh_plugin_marching_cubes semesh_plugin_semantic_tsdf semesh_plugin_ply)

# Fuzz targets replayed on their seed corpus and on the findings kept in tests/fuzz_regressions.
semesh_add_test(test_fuzz_regressions fuzz/test_fuzz_regressions.cpp LIBS semesh_fuzz_seeds)
add_dependencies(test_fuzz_regressions semesh_plugin_coco_panoptic)

# semesh's integrator and Open3D's VoxelBlockGrid on the same scans: their surfaces agree
# (only where libopen3d-dev was found; the benchmark's --check).
if(TARGET bench_open3d_tsdf)
  add_test(NAME open3d_tsdf_agrees COMMAND bench_open3d_tsdf --beams 32 --scans 10 --check)
  set_tests_properties(open3d_tsdf_agrees PROPERTIES TIMEOUT 600)
endif()
