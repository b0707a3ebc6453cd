# Benchmarks of the hot stages (Google Benchmark); results in docs/benchmarks.md.
find_package(benchmark REQUIRED)
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE semesh semesh_sim benchmark::benchmark)
semesh_set_warnings(bench_io)
