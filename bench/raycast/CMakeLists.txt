add_executable(bench_raycast bench_raycast.cpp)
target_compile_options(bench_raycast PRIVATE -Wall -Wextra)
target_link_libraries(bench_raycast PRIVATE aimpath::raycast)
