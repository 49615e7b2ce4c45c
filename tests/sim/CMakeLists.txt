aimpath_test(sim_tests
  SOURCES
    hydrodynamics_test.cpp
    thrusters_test.cpp
    world_test.cpp
    control_test.cpp
  DEPS aimpath::sim)
