# Benchmarks measure and write figures; they assert nothing (tests do).
# Run: tools/run_benchmarks.sh, which refreshes docs/performance.md.
find_package(benchmark REQUIRED)
add_executable(hmcl_benchmarks bench_control_step.cpp bench_closed_loop.cpp bench_plant_tolerance.cpp
  bench_replay.cpp bench_plant_integrators.cpp bench_frame_decode.cpp)
target_link_libraries(hmcl_benchmarks PRIVATE hmcl::sim benchmark::benchmark_main)
