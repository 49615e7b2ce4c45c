aimpath_test(cloud_tests
  SOURCES
    knn_test.cpp
    voxel_grid_test.cpp
    outlier_removal_test.cpp
    spacing_test.cpp
    dvl_beams_test.cpp
    normals_test.cpp
    normals_grid_test.cpp
  DEPS aimpath::cloud)
# normals_grid_test looks into the stage (src/cloud/normals_grid.hpp).
target_include_directories(cloud_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/cloud)
