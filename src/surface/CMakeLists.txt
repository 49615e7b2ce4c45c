# surface: plane fit (DVL, RANSAC) and meshing (organized grid, 2.5D Delaunay).
aimpath_module(surface
  SOURCES
    plane_fit.cpp
    level.cpp
    dvl_plane.cpp
    topology.cpp
    mesh_ops.cpp
    organized_mesher.cpp
    delaunay2d.cpp
    delaunay_mesher.cpp
    mesher.cpp
  DEPS aimpath::cloud
  PRIVATE_DEPS CGAL::CGAL nanoflann::nanoflann)
# The triangulator's float filters (exact_predicates.hpp) carry error bounds derived for
# products and sums each rounded once: no contraction into FMAs (only AIMPATH_NATIVE builds
# could contract; the default x86-64 target has no FMA).
set_source_files_properties(delaunay2d.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
