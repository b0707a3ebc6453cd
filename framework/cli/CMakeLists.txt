# The semesh command. It is a front end: it may use the simulator, the framework library
# does not.
add_executable(semesh_cli
  main.cpp
  cmd_sim.cpp
  cmd_eval.cpp
  cmd_plugins.cpp
  cmd_run.cpp
  cmd_bench.cpp
  cmd_eval_mesh.cpp
  cmd_ablate.cpp
  cmd_view.cpp
  cmd_remesh.cpp
  eval_pictures.cpp
  ablation_plots.cpp
  bench_support.cpp
)
set_target_properties(semesh_cli PROPERTIES OUTPUT_NAME semesh)
target_link_libraries(semesh_cli PRIVATE semesh semesh_sim semesh_eval semesh_view)
target_compile_definitions(semesh_cli PRIVATE SEMESH_VERSION_STRING="${PROJECT_VERSION}")
semesh_set_warnings(semesh_cli)

install(TARGETS semesh_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
