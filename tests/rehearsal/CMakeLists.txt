# As aimpath_test, with the test names prefixed "rehearsal." (`ctest -R rehearsal`).
add_executable(rehearsal_tests
  scenario_test.cpp
  sensors_test.cpp
  render_test.cpp
  rehearsal_test.cpp)
target_compile_options(rehearsal_tests PRIVATE -Wall -Wextra)
target_compile_definitions(rehearsal_tests PRIVATE AIMPATH_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/data/scenarios")
target_link_libraries(rehearsal_tests PRIVATE aimpath::rehearsal GTest::gtest GTest::gtest_main)
gtest_discover_tests(rehearsal_tests TEST_PREFIX "rehearsal." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
