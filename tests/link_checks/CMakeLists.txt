aimpath_test(link_checks_tests
  SOURCES trajectory_test.cpp
  DEPS aimpath::link_checks aimpath::motion)
