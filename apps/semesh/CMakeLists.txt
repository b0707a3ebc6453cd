# The semesh command: the top layer, it may use every library; nothing uses it.
# Debian's CLI11 (libcli11-dev, header-only) parses its command line.
find_package(CLI11 CONFIG REQUIRED)

# What the executable and the tools module share: option checks, the parse-and-run loop,
# child runs and the Slurm executor (batch and ablate both start runs).
add_library(semesh_cli_common STATIC command_line.cpp child_run.cpp slurm_jobs.cpp)
set_target_properties(semesh_cli_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(semesh_cli_common PUBLIC semesh CLI11::CLI11)
# Runs and ablations record the version that made them (a newer semesh redoes them).
target_compile_definitions(semesh_cli_common PUBLIC SEMESH_VERSION_STRING="${PROJECT_VERSION}")
semesh_set_warnings(semesh_cli_common)

# The tools (sim, eval, bench, ablate, view, info): a module beside libsemesh, loaded by the
# executable only when one of them runs, so that VTK, PCL's I/O, Embree and OpenCV's image
# codecs cost nothing to `semesh run` (main.cpp).
add_library(semesh_tools MODULE
  tools_main.cpp
  cmd_sim.cpp
  cmd_eval.cpp
  cmd_eval_mesh.cpp
  cmd_bench.cpp
  cmd_bench_pipeline.cpp
  cmd_ablate.cpp
  ablate_grid.cpp
  ablation_plots.cpp
  eval_pictures.cpp
  cmd_view.cpp
  cmd_info.cpp
  info_folder.cpp
)
set_target_properties(semesh_tools PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/semesh
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON INSTALL_RPATH "$ORIGIN/..")
target_link_libraries(semesh_tools PRIVATE semesh_cli_common semesh semesh_sim semesh_rosbag_io semesh_eval semesh_view
  semesh_bench_support)
semesh_set_warnings(semesh_tools)
install(TARGETS semesh_tools LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/semesh)

add_executable(semesh_cli
  main.cpp
  cmd_run.cpp
  cmd_plugins.cpp
  cmd_batch.cpp
  batch_list.cpp
  cmd_remesh.cpp
)
set_target_properties(semesh_cli PROPERTIES OUTPUT_NAME semesh)
target_link_libraries(semesh_cli PRIVATE semesh_cli_common semesh Boost::filesystem)
# Only the libraries the executable's own code calls are loaded with it.
target_link_options(semesh_cli PRIVATE -Wl,--as-needed)
target_compile_definitions(semesh_cli PRIVATE SEMESH_TOOLS_MODULE_FROM_BIN="../${CMAKE_INSTALL_LIBDIR}/semesh/libsemesh_tools.so")
add_dependencies(semesh_cli semesh_tools)
semesh_set_warnings(semesh_cli)

install(TARGETS semesh_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
