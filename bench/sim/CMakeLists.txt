# Simulated seconds per wall second at 500 Hz: vehicle + arm + hydrodynamics + controllers.
add_executable(bench_sim bench_sim.cpp)
target_compile_options(bench_sim PRIVATE -Wall -Wextra)
target_link_libraries(bench_sim PRIVATE aimpath::sim benchmark::benchmark)

# A whole rehearsal (aimpath sim without its files) per built-in scenario.
add_executable(bench_rehearsal bench_rehearsal.cpp)
target_compile_options(bench_rehearsal PRIVATE -Wall -Wextra)
target_link_libraries(bench_rehearsal PRIVATE aimpath::rehearsal benchmark::benchmark)
