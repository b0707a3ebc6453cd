# Benchmarks of the hot stages (Google Benchmark); results in docs/benchmarks.md.
find_package(benchmark REQUIRED)
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE semesh semesh_sim benchmark::benchmark)
semesh_set_warnings(bench_io)

add_executable(bench_segmenter bench_segmenter.cpp)
target_link_libraries(bench_segmenter PRIVATE semesh semesh_sim benchmark::benchmark yaml-cpp)
target_compile_definitions(bench_segmenter PRIVATE SEMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(bench_segmenter semesh_plugin_onnx_segmenter)
semesh_set_warnings(bench_segmenter)
