add_executable(bench_raycast bench_raycast.cpp)
target_compile_options(bench_raycast PRIVATE -Wall -Wextra)
target_link_libraries(bench_raycast PRIVATE aimpath::raycast)
target_include_directories(bench_raycast PRIVATE ${PROJECT_SOURCE_DIR}/src/raycast)
