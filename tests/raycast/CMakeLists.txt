aimpath_test(raycast_tests
  SOURCES
    watertight_test.cpp
    bvh_test.cpp
    vertical_grid_test.cpp
  DEPS aimpath::raycast GTest::gmock)
