# cloud: neighbour queries, filters (voxel grid, statistical outliers), point spacing,
# DVL beam input.
aimpath_module(cloud
  SOURCES
    knn.cpp
    voxel_grid.cpp
    outlier_removal.cpp
    spacing.cpp
    dvl_beams.cpp
  DEPS aimpath::io
  PRIVATE_DEPS nanoflann::nanoflann nlohmann_json::nlohmann_json)
