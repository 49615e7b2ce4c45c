aimpath_test(motion_tests
  SOURCES motion_test.cpp
  DEPS aimpath::motion)
