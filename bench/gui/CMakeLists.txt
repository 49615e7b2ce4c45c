# The console's frame time, end to end as it runs: `aimpath console` under Xvfb with Mesa's
# software renderer on a 1M-triangle scan (needs xvfb-run; skipped without it).
add_executable(bench_console_frame bench_console_frame.cpp)
target_compile_options(bench_console_frame PRIVATE -Wall -Wextra)
target_link_libraries(bench_console_frame PRIVATE aimpath::io)
target_compile_definitions(bench_console_frame PRIVATE AIMPATH_EXE="$<TARGET_FILE:aimpath>")
add_dependencies(bench_console_frame aimpath)
