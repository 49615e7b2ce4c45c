# Arm-stage benchmarks (Google Benchmark).
add_executable(bench_time_optimal bench_time_optimal.cpp)
target_compile_options(bench_time_optimal PRIVATE -Wall -Wextra)
target_link_libraries(bench_time_optimal PRIVATE aimpath::arm benchmark::benchmark benchmark::benchmark_main)

add_executable(bench_place bench_place.cpp)
target_compile_options(bench_place PRIVATE -Wall -Wextra)
target_link_libraries(bench_place PRIVATE aimpath::arm benchmark::benchmark benchmark::benchmark_main)
