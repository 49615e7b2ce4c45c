# Meshing speed: organized grid (256×512 range image) and 2.5D Delaunay (1M points).
add_executable(bench_mesh bench_mesh.cpp)
target_compile_options(bench_mesh PRIVATE -Wall -Wextra)
target_link_libraries(bench_mesh PRIVATE aimpath::surface CGAL::CGAL benchmark::benchmark)
