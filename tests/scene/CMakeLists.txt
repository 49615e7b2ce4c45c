aimpath_test(scene_tests
  SOURCES scene_test.cpp sampling_test.cpp
  DEPS aimpath::scene)
