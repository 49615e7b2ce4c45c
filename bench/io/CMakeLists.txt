add_executable(bench_io bench_io.cpp)
target_compile_options(bench_io PRIVATE -Wall -Wextra)
target_compile_definitions(bench_io PRIVATE AIMPATH_REAL_DATA="${AIMPATH_REAL_DATA_DIR}")
target_link_libraries(bench_io PRIVATE aimpath::io benchmark::benchmark benchmark::benchmark_main)
