# Cloud-stage and plane-fit benchmarks (Google Benchmark). Figures: docs/performance.md.
add_executable(bench_plane bench_plane.cpp)
target_compile_options(bench_plane PRIVATE -Wall -Wextra)
target_link_libraries(bench_plane PRIVATE aimpath::surface benchmark::benchmark)

add_executable(bench_cloud bench_cloud.cpp)
target_compile_options(bench_cloud PRIVATE -Wall -Wextra)
target_link_libraries(bench_cloud PRIVATE aimpath::cloud benchmark::benchmark)

add_executable(bench_normals bench_normals.cpp)
target_compile_options(bench_normals PRIVATE -Wall -Wextra)
target_link_libraries(bench_normals PRIVATE aimpath::cloud benchmark::benchmark)
