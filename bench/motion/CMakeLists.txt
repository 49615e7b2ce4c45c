add_executable(bench_motion bench_motion.cpp)
target_compile_options(bench_motion PRIVATE -Wall -Wextra)
target_link_libraries(bench_motion PRIVATE aimpath::arm)
