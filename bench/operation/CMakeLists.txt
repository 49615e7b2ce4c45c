# The operator's wait end to end: `aimpath plan` against `aimpath mesh` on a 1M-point scan,
# each as the command runs (a child process).
add_executable(bench_plan bench_plan.cpp)
target_compile_options(bench_plan PRIVATE -Wall -Wextra)
target_compile_definitions(bench_plan PRIVATE AIMPATH_BINARY="$<TARGET_FILE:aimpath>")
target_link_libraries(bench_plan PRIVATE aimpath::io aimpath::scene)
add_dependencies(bench_plan aimpath)
