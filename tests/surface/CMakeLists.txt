aimpath_test(surface_tests
  SOURCES
    plane_fit_test.cpp
    dvl_plane_test.cpp
    topology_test.cpp
    mesh_ops_test.cpp
    organized_mesher_test.cpp
    delaunay_mesher_test.cpp
    mesher_test.cpp
  DEPS aimpath::surface)
