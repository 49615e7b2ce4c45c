aimpath_test(collision_tests
  SOURCES checker_test.cpp motion_check_test.cpp transit_test.cpp
  DEPS aimpath::collision)
