aimpath_test(collision_tests
  SOURCES checker_test.cpp capsule_bvh_test.cpp motion_check_test.cpp transit_test.cpp self_collision_test.cpp
  DEPS aimpath::collision)
# capsule_bvh_test checks the stage's private tree against brute force.
target_include_directories(collision_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/collision)
