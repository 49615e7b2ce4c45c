aimpath_test(raycast_tests
  SOURCES
    watertight_test.cpp
    bvh_test.cpp
    vertical_grid_test.cpp
    float_round_test.cpp
    box_ray_test.cpp
  DEPS aimpath::raycast GTest::gmock)
# The tests look into the stage: the private ray preparation (watertight.hpp), the
# tree (bvh_node.hpp), the instruction sets (bvh_isa.hpp); headers of src/raycast.
target_include_directories(raycast_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/raycast)
