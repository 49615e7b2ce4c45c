# As aimpath_test, with the test names prefixed "sim." so that `ctest -R sim` selects the
# simulator's tests (its suites are World, ClosedLoop, … like every stage's).
add_executable(sim_tests
  hydrodynamics_test.cpp
  thrusters_test.cpp
  world_test.cpp
  control_test.cpp)
target_compile_options(sim_tests PRIVATE -Wall -Wextra)
target_link_libraries(sim_tests PRIVATE aimpath::sim GTest::gtest GTest::gtest_main)
gtest_discover_tests(sim_tests TEST_PREFIX "sim." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
