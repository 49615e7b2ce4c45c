aimpath_test(raycast_tests
  SOURCES
    watertight_test.cpp
    bvh_test.cpp
    vertical_grid_test.cpp
    float_round_test.cpp
    box_ray_test.cpp
  DEPS aimpath::raycast GTest::gmock)
# watertight_test also checks the private ray preparation (src/raycast/watertight.hpp).
target_include_directories(raycast_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/raycast)
