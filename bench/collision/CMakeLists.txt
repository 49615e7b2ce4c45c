# Collision-stage benchmarks (Google Benchmark).
add_executable(bench_collision bench_collision.cpp)
target_compile_options(bench_collision PRIVATE -Wall -Wextra)
target_link_libraries(bench_collision PRIVATE aimpath::collision benchmark::benchmark benchmark::benchmark_main)
