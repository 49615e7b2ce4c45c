# surface: plane fit (DVL, RANSAC) and meshing (organized grid, 2.5D Delaunay).
aimpath_module(surface
  SOURCES
    plane_fit.cpp
    dvl_plane.cpp
    topology.cpp
    mesh_ops.cpp
    organized_mesher.cpp
    delaunay2d.cpp
    delaunay_mesher.cpp
    mesher.cpp
  DEPS aimpath::cloud
  PRIVATE_DEPS CGAL::CGAL nanoflann::nanoflann)
