aimpath_test(cloud_tests
  SOURCES
    knn_test.cpp
    voxel_grid_test.cpp
    outlier_removal_test.cpp
    spacing_test.cpp
    dvl_beams_test.cpp
    normals_test.cpp
  DEPS aimpath::cloud)
