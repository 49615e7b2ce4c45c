add_executable(bench_link bench_link.cpp)
target_compile_options(bench_link PRIVATE -Wall -Wextra)
target_link_libraries(bench_link PRIVATE aimpath::link aimpath::link_checks aimpath::arm aimpath::motion Threads::Threads)
