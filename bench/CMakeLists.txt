# Google Benchmark binaries; each runs its baseline in the same process on the same data.
find_package(benchmark REQUIRED)
add_executable(bench_spec bench_spec.cpp)
target_link_libraries(bench_spec PRIVATE binpick::spec benchmark::benchmark)
