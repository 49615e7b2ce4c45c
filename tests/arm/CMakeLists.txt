aimpath_test(arm_tests
  SOURCES arm_test.cpp time_optimal_test.cpp approach_test.cpp place_test.cpp
  DEPS aimpath::arm)
target_compile_definitions(arm_tests PRIVATE AIMPATH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
