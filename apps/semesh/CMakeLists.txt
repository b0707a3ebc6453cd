# The semesh command: the top layer, it may use every library; nothing uses it.
# Debian's CLI11 (libcli11-dev, header-only) parses its command line.
find_package(CLI11 CONFIG REQUIRED)
add_executable(semesh_cli
  main.cpp
  command_line.cpp
  cmd_sim.cpp
  cmd_eval.cpp
  cmd_plugins.cpp
  cmd_run.cpp
  cmd_bench.cpp
  cmd_bench_pipeline.cpp
  cmd_eval_mesh.cpp
  cmd_ablate.cpp
  ablate_grid.cpp
  slurm_jobs.cpp
  child_run.cpp
  batch_list.cpp
  cmd_batch.cpp
  cmd_view.cpp
  cmd_remesh.cpp
  cmd_info.cpp
  info_folder.cpp
  eval_pictures.cpp
  ablation_plots.cpp
)
set_target_properties(semesh_cli PROPERTIES OUTPUT_NAME semesh)
target_link_libraries(semesh_cli PRIVATE semesh semesh_sim semesh_rosbag_io semesh_eval semesh_view semesh_bench_support CLI11::CLI11)
target_compile_definitions(semesh_cli PRIVATE SEMESH_VERSION_STRING="${PROJECT_VERSION}")
semesh_set_warnings(semesh_cli)

install(TARGETS semesh_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
