# Benchmarks of the hot stages (Google Benchmark); results in docs/benchmarks.md.

# What `semesh bench` and the benchmark programs share: simulated scans, stages made from
# plugins, timing statistics.
add_library(semesh_bench_support STATIC support/bench_support.cpp)
target_include_directories(semesh_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
target_link_libraries(semesh_bench_support PUBLIC semesh semesh_sim yaml-cpp)
semesh_set_warnings(semesh_bench_support)
find_package(benchmark REQUIRED)
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE semesh semesh_sim benchmark::benchmark opencv_imgcodecs opencv_imgproc)
semesh_set_warnings(bench_io)

add_executable(bench_segmenter bench_segmenter.cpp)
target_link_libraries(bench_segmenter PRIVATE semesh semesh_sim benchmark::benchmark yaml-cpp)
target_compile_definitions(bench_segmenter PRIVATE SEMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(bench_segmenter semesh_plugin_onnx_segmenter)
semesh_set_warnings(bench_segmenter)

# semesh's integrator against Open3D's VoxelBlockGrid on the same scans, when Debian's
# libopen3d-dev is installed (scripts/deps.sh installs it; a build without it skips this).
find_package(Open3D QUIET)
if(Open3D_FOUND)
  add_executable(bench_open3d_tsdf bench_open3d_tsdf.cpp)
  target_link_libraries(bench_open3d_tsdf PRIVATE semesh semesh_bench_support Open3D::Open3D yaml-cpp)
  add_dependencies(bench_open3d_tsdf semesh_plugin_semantic_tsdf)
  semesh_set_warnings(bench_open3d_tsdf)
  message(STATUS "Open3D ${Open3D_VERSION} found: building bench_open3d_tsdf")
else()
  message(STATUS "Open3D not found: bench_open3d_tsdf (the Open3D comparison) is not built")
endif()
