# cloud: neighbour queries, filters (voxel grid, statistical outliers), point spacing,
# DVL beam input, robust normals at the tool's scale.
aimpath_module(cloud
  SOURCES
    knn.cpp
    voxel_grid.cpp
    outlier_removal.cpp
    spacing.cpp
    dvl_beams.cpp
    normals.cpp
    normals_fit.hpp
    normals_grid.hpp
    normals_quadratic.hpp
  DEPS aimpath::core
  PRIVATE_DEPS aimpath::common Threads::Threads nanoflann::nanoflann)
