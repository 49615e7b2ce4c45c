aimpath_test(path_tests
  SOURCES
    surface_model_test.cpp
    trajectory_test.cpp
    targets_test.cpp
    flat_test.cpp
    transect_test.cpp
    quality_test.cpp
    template_curve_test.cpp
    trajectory_io_test.cpp
    planner_test.cpp
    noisy_surface_test.cpp
  DEPS aimpath::path aimpath::scene aimpath::io)
