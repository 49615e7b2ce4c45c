aimpath_test(motion_tests
  SOURCES motion_test.cpp timing_jerk_test.cpp
  DEPS aimpath::motion)
