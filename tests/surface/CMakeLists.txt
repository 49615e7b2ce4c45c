aimpath_test(surface_tests
  SOURCES
    plane_fit_test.cpp
    dvl_plane_test.cpp
    topology_test.cpp
    mesh_ops_test.cpp
    organized_mesher_test.cpp
    delaunay_mesher_test.cpp
    delaunay_holes_test.cpp
    mesher_test.cpp
    hilbert_order_test.cpp
    delaunay2d_test.cpp
  DEPS aimpath::surface aimpath::io)
# hilbert_order_test and delaunay2d_test check private helpers of the Delaunay mesher;
# delaunay2d_test compares with CGAL's triangulation.
target_include_directories(surface_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/surface)
target_link_libraries(surface_tests PRIVATE CGAL::CGAL)
